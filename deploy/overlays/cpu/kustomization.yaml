# CPU policy servers (Debian's LibTorch, the demo policy).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
bases: ["../../base"]  # (resources: in newer kustomize)
