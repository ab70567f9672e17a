# Robots (pods labelled actioncache.io/role=robot) reach policy servers
# only; only policy servers and admins (actioncache.io/role=admin) reach
# the cache. Prometheus (actioncache.io/role=monitoring) reaches the
# metrics ports.
# The health-only ports (50053, 50054) need no rule: the kubelet probes
# from the pod's node, and traffic from the node is always allowed.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: cache-service
spec:
  podSelector:
    matchLabels: {app: cache-service}
  policyTypes: [Ingress]
  ingress:
    - from:
        - podSelector: {matchLabels: {app: policy-server}}
        - podSelector: {matchLabels: {actioncache.io/role: admin}}
      ports: [{port: 50052}]
    - from:
        - podSelector: {matchLabels: {actioncache.io/role: monitoring}}
      ports: [{port: 9462}]
---
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: policy-server
spec:
  podSelector:
    matchLabels: {app: policy-server}
  policyTypes: [Ingress]
  ingress:
    - from:
        - podSelector: {matchLabels: {actioncache.io/role: robot}}
        - podSelector: {matchLabels: {actioncache.io/role: admin}}
      ports: [{port: 50051}]
    - from:
        - podSelector: {matchLabels: {actioncache.io/role: monitoring}}
      ports: [{port: 9461}]
