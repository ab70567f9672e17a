# policy_server replicas: stateless (episodes live in the cache service),
# so any number behind one headless Service; gRPC clients balance per
# call over its DNS (target dns:///policy-server.NAMESPACE.svc.cluster.local:50051,
# round_robin). The gpu overlay asks each replica for one nvidia.com/gpu.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: policy-server
spec:
  replicas: 2
  selector:
    matchLabels: {app: policy-server}
  template:
    metadata:
      labels: {app: policy-server}
    spec:
      securityContext: {runAsNonRoot: true, runAsUser: 10001}
      terminationGracePeriodSeconds: 30
      containers:
        - name: policy-server
          image: actioncache/policy-server:latest
          command: ["policy_server"]
          args:
            - --listen=0.0.0.0:50051
            - --health_listen=0.0.0.0:50054
            - --metrics_listen=0.0.0.0:9461
            - --model=/opt/actioncache/models/demo_policy.pt
            - --cache=cache-service:50052
            - --cache_namespace=demo
            - --cache_tls_ca=/etc/actioncache/tls/ca.crt
            - --cache_tls_cert=/etc/actioncache/tls/cache-client.crt
            - --cache_tls_key=/etc/actioncache/tls/cache-client.key
            - --tls_cert=/etc/actioncache/tls/tls.crt
            - --tls_key=/etc/actioncache/tls/tls.key
            - --tls_client_ca=/etc/actioncache/tls/ca.crt
            - --token_file=/etc/actioncache/tls/tokens
            - --t_hit=0.85
            - --n_hit=1
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: health, containerPort: 50054}
            - {name: metrics, containerPort: 9461}
          # TLS on 50051; the kubelet's gRPC probes use the plaintext
          # health-only port (--health_listen).
          readinessProbe:
            grpc: {port: 50054, service: actioncache.v1.PolicyService}
            periodSeconds: 5
          livenessProbe:
            grpc: {port: 50054}
            initialDelaySeconds: 60
            periodSeconds: 10
          resources:
            requests: {cpu: "2", memory: 4Gi}
            limits: {memory: 16Gi}
          volumeMounts:
            - {name: tls, mountPath: /etc/actioncache/tls, readOnly: true}
      volumes:
        - name: tls
          secret: {secretName: actioncache-policy-tls}
---
apiVersion: v1
kind: Service
metadata:
  name: policy-server
spec:
  clusterIP: None
  selector: {app: policy-server}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
    - {name: metrics, port: 9461, targetPort: metrics}
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: policy-server
spec:
  minAvailable: 1
  selector:
    matchLabels: {app: policy-server}
