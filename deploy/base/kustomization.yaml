# ActionCache on Kubernetes: render with `kubectl kustomize deploy/overlays/cpu`
# (or gpu). The TLS Secrets are yours to create (scripts/make_dev_certs.sh
# makes development ones):
#   kubectl create secret generic actioncache-cache-tls \
#     --from-file=tls.crt=cache.pem --from-file=tls.key=cache.key \
#     --from-file=ca.crt=ca.pem --from-file=tokens=cache_tokens.txt
#   kubectl create secret generic actioncache-policy-tls \
#     --from-file=tls.crt=policy.pem --from-file=tls.key=policy.key \
#     --from-file=ca.crt=ca.pem --from-file=tokens=policy_tokens.txt \
#     --from-file=cache-client.crt=policy-client.pem \
#     --from-file=cache-client.key=policy-client.key
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
commonLabels:
  app.kubernetes.io/part-of: actioncache
resources:
  - cache-service.yaml
  - policy-server.yaml
  - network-policy.yaml
