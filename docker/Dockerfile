# The ActionCache services on Debian bookworm, CPU. One multi-stage file:
#   docker build -f docker/Dockerfile --target cache-service -t actioncache/cache-service .
#   docker build -f docker/Dockerfile --target policy-server -t actioncache/policy-server .
#   docker build -f docker/Dockerfile --target fleet         -t actioncache/fleet .
# The build stage has the -dev packages (scripts/install_deps.sh); the
# runtime stages only the shared libraries the binaries load, a non-root
# user, and a healthcheck through grpc.health.v1 (actioncache_cli health).

FROM debian:bookworm AS build
WORKDIR /opt/actioncache
COPY scripts/install_deps.sh scripts/
RUN scripts/install_deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
# The tokenizer plugin's path is compiled in: build where the runtime
# stages keep it. No tests, so no crash points in the binaries.
RUN BUILD_DIR=/opt/actioncache/build JOBS=${JOBS:-4} \
    CMAKE_FLAGS="-DACTIONCACHE_BUILD_TESTS=OFF -DACTIONCACHE_BUILD_BENCH=OFF" \
    scripts/build.sh \
      cache_service policy_server actioncache_cli fleet ac_spm_shim

FROM debian:bookworm-slim AS runtime
RUN apt-get update -q && apt-get install -y -q --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libabsl20220623 libspdlog1.10 libfmt9 \
      libsqlite3-0 libssl3 libprometheus-cpp-core1.0 libcpp-httplib0.11 \
      zlib1g libtcmalloc-minimal4 ca-certificates \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --home-dir /var/lib/actioncache \
         --create-home actioncache
COPY --from=build /opt/actioncache/build/client/actioncache_cli /usr/local/bin/
USER actioncache
WORKDIR /var/lib/actioncache

FROM runtime AS cache-service
COPY --from=build /opt/actioncache/build/cache_service/cache_service /usr/local/bin/
VOLUME /var/lib/actioncache
EXPOSE 50052 9462
EXPOSE 50053
HEALTHCHECK --interval=10s --timeout=5s --start-period=30s \
  CMD ["actioncache_cli", "--target=127.0.0.1:50053", "--wait_ms=3000", \
       "health", "actioncache.v1.CacheService"]
# Refuses to start without credentials (TLS or --token_file) unless given
# --allow_insecure_remote: see docs/DEPLOYMENT.md.
ENTRYPOINT ["cache_service", "--listen=0.0.0.0:50052", \
            "--health_listen=0.0.0.0:50053", \
            "--db_path=/var/lib/actioncache/cache.db", \
            "--metrics_listen=0.0.0.0:9462"]

FROM runtime AS torch-runtime
USER root
RUN apt-get update -q && apt-get install -y -q --no-install-recommends \
      libtorch1.13 libopenblas0-pthread libjpeg62-turbo libsentencepiece0 \
    && rm -rf /var/lib/apt/lists/*
USER actioncache

FROM torch-runtime AS policy-server
COPY --from=build /opt/actioncache/build/server/policy_server /usr/local/bin/
COPY --from=build /opt/actioncache/build/server/engine/libac_spm_shim.so \
     /opt/actioncache/build/server/engine/
COPY --from=build /opt/actioncache/models/demo_policy.pt /opt/actioncache/models/
EXPOSE 50051 9461
EXPOSE 50054
HEALTHCHECK --interval=10s --timeout=5s --start-period=60s \
  CMD ["actioncache_cli", "--target=127.0.0.1:50054", "--wait_ms=3000", \
       "health", "actioncache.v1.PolicyService"]
# Needs credentials or --allow_insecure_remote, as cache-service does.
ENTRYPOINT ["policy_server", "--listen=0.0.0.0:50051", \
            "--health_listen=0.0.0.0:50054", \
            "--metrics_listen=0.0.0.0:9461"]
CMD ["--model=/opt/actioncache/models/demo_policy.pt"]

FROM torch-runtime AS fleet
COPY --from=build /opt/actioncache/build/sim/fleet/fleet /usr/local/bin/
ENTRYPOINT ["fleet"]
