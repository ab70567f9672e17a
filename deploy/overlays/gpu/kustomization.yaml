# One NVIDIA GPU per policy server, the CUDA image (docker/Dockerfile.cuda).
# (patchesJson6902 and commonLabels: understood by Debian's kubectl 1.20 and
# by current ones.)
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
bases: ["../../base"]  # (resources: in newer kustomize)
images:
  - name: actioncache/policy-server
    newName: actioncache/policy-server-cuda
patchesJson6902:
  - target: {group: apps, version: v1, kind: Deployment, name: policy-server}
    path: gpu-patch.yaml
