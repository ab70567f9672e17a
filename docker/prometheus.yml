# Prometheus scraping the compose services' /metrics (docs/METRICS.md).
global:
  scrape_interval: 5s
scrape_configs:
  - job_name: cache_service
    static_configs: [{targets: ["cache:9462"]}]
  - job_name: policy_server
    static_configs: [{targets: ["policy:9461", "policy-2:9461"]}]
