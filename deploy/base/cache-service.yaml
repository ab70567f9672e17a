# cache_service: one replica. It owns the namespaces, episodes and the
# replacement policy's state in memory, with SQLite (WAL, synchronous=FULL)
# on its volume as the durable store; two writers on one file, or two
# caches with diverging entries, would break the commit semantics. A
# restart recovers every committed entry from the volume (kill -9 safe);
# policy servers fall back to full NFE while it is away.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: cache-service
spec:
  serviceName: cache-service
  replicas: 1
  selector:
    matchLabels: {app: cache-service}
  template:
    metadata:
      labels: {app: cache-service}
    spec:
      securityContext: {runAsNonRoot: true, runAsUser: 10001, fsGroup: 10001}
      terminationGracePeriodSeconds: 30
      containers:
        - name: cache-service
          image: actioncache/cache-service:latest
          command: ["cache_service"]
          args:
            - --listen=0.0.0.0:50052
            - --health_listen=0.0.0.0:50053
            - --db_path=/var/lib/actioncache/cache.db
            - --metrics_listen=0.0.0.0:9462
            - --tls_cert=/etc/actioncache/tls/tls.crt
            - --tls_key=/etc/actioncache/tls/tls.key
            - --tls_client_ca=/etc/actioncache/tls/ca.crt
            - --token_file=/etc/actioncache/tls/tokens
            - --admin_creates_namespaces=false
          ports:
            - {name: grpc, containerPort: 50052}
            - {name: health, containerPort: 50053}
            - {name: metrics, containerPort: 9462}
          # The kubelet's gRPC probes speak no TLS: they call the plaintext
          # port that serves grpc.health.v1 alone (--health_listen).
          readinessProbe:
            grpc: {port: 50053, service: actioncache.v1.CacheService}
            periodSeconds: 5
          livenessProbe:
            grpc: {port: 50053}
            initialDelaySeconds: 30
            periodSeconds: 10
          resources:
            requests: {cpu: "2", memory: 4Gi}
            limits: {memory: 8Gi}
          volumeMounts:
            - {name: data, mountPath: /var/lib/actioncache}
            - {name: tls, mountPath: /etc/actioncache/tls, readOnly: true}
      volumes:
        - name: tls
          secret: {secretName: actioncache-cache-tls}
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests: {storage: 20Gi}
---
apiVersion: v1
kind: Service
metadata:
  name: cache-service
spec:
  selector: {app: cache-service}
  ports:
    - {name: grpc, port: 50052, targetPort: grpc}
    - {name: metrics, port: 9462, targetPort: metrics}
