# ActionCache on one host: a cache_service with its SQLite file on a
# named volume, a CPU policy_server serving the demo policy (a second one
# with --profile replicas), the simulated SO-101 fleet, and Prometheus
# scraping both services. GPU: add -f docker-compose.gpu.yml.
#
#   docker-compose build && docker-compose up
#   docker-compose --profile replicas up      # two policy_servers
#
# Ports are published on 127.0.0.1 only; the services talk plaintext,
# without credentials, over the compose network (--allow_insecure_remote):
# this file is for trying the stack on one host. Across hosts, run them
# with TLS and tokens (deploy/ and docs/DEPLOYMENT.md). The healthchecks
# use each server's plaintext health-only port (--health_listen), which
# keeps working once the main port speaks TLS. Each service states its entrypoint and healthcheck
# here, so scripts/compose_native.py can run the same commands without
# Docker, read from `docker-compose config`.
services:
  cache:
    build: {context: ., dockerfile: docker/Dockerfile, target: cache-service}
    image: actioncache/cache-service:latest
    entrypoint: ["cache_service", "--listen=0.0.0.0:50052",
                 "--health_listen=0.0.0.0:50053",
                 "--db_path=/var/lib/actioncache/cache.db",
                 "--metrics_listen=0.0.0.0:9462", "--allow_insecure_remote"]
    healthcheck:
      test: ["CMD", "actioncache_cli", "--target=127.0.0.1:50053",
             "--wait_ms=3000", "health", "actioncache.v1.CacheService"]
      interval: 10s
      start_period: 30s
    volumes: ["cache-data:/var/lib/actioncache"]
    ports: ["127.0.0.1:50052:50052", "127.0.0.1:50053:50053",
            "127.0.0.1:9462:9462"]
    stop_grace_period: 10s

  policy:
    build: {context: ., dockerfile: docker/Dockerfile, target: policy-server}
    image: actioncache/policy-server:latest
    entrypoint: &policy_entrypoint
      ["policy_server", "--listen=0.0.0.0:50051",
       "--health_listen=0.0.0.0:50054", "--metrics_listen=0.0.0.0:9461",
       "--allow_insecure_remote"]
    command: &policy_command
      ["--model=/opt/actioncache/models/demo_policy.pt",
       "--cache=cache:50052", "--cache_namespace=demo",
       "--t_hit=0.85", "--n_hit=1"]
    healthcheck: &policy_health
      test: ["CMD", "actioncache_cli", "--target=127.0.0.1:50054",
             "--wait_ms=3000", "health", "actioncache.v1.PolicyService"]
      interval: 10s
      start_period: 60s
    depends_on:
      cache: {condition: service_healthy}
    ports: ["127.0.0.1:50051:50051", "127.0.0.1:50054:50054",
            "127.0.0.1:9461:9461"]
    stop_grace_period: 10s

  policy-2:
    image: actioncache/policy-server:latest
    profiles: ["replicas"]
    entrypoint: *policy_entrypoint
    command: *policy_command
    healthcheck: *policy_health
    depends_on:
      cache: {condition: service_healthy}
    ports: ["127.0.0.1:50061:50051", "127.0.0.1:50064:50054",
            "127.0.0.1:9471:9461"]

  fleet:
    build: {context: ., dockerfile: docker/Dockerfile, target: fleet}
    image: actioncache/fleet:latest
    entrypoint: ["fleet", "--policy_target=policy:50051"]
    command: ["--robots=8", "--episodes=48"]
    depends_on:
      policy: {condition: service_healthy}

  prometheus:
    image: prom/prometheus:v2.42.0
    entrypoint: ["prometheus", "--config.file=/etc/prometheus/prometheus.yml",
                 "--web.listen-address=0.0.0.0:9090",
                 "--storage.tsdb.path=/prometheus"]
    volumes: ["./docker/prometheus.yml:/etc/prometheus/prometheus.yml:ro"]
    ports: ["127.0.0.1:9090:9090"]

volumes:
  cache-data: {}
