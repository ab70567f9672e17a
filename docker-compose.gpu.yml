# The policy_server on an NVIDIA GPU (NVIDIA Container Toolkit), built from
# docker/Dockerfile.cuda against the CUDA LibTorch of a PyTorch image:
#   docker-compose -f docker-compose.yml -f docker-compose.gpu.yml up
services:
  policy:
    build: {context: ., dockerfile: docker/Dockerfile.cuda}
    image: actioncache/policy-server-cuda:latest
    command: ["--model=/opt/actioncache/models/demo_policy.pt",
              "--device=cuda:0", "--cache=cache:50052",
              "--cache_namespace=demo", "--t_hit=0.85", "--n_hit=1"]
    deploy:
      resources:
        reservations:
          devices:
            - driver: nvidia
              count: 1
              capabilities: [gpu]
