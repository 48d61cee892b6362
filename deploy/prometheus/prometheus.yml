# Prometheus scrape configuration for punctual-service (start the service with
# `--metrics-listen 127.0.0.1:9464` or `metrics: {listen: ...}` in service.yaml).
# Check: promtool check config deploy/prometheus/prometheus.yml
global:
  scrape_interval: 15s
  evaluation_interval: 15s

rule_files:
  - punctual-alerts.yml

scrape_configs:
  - job_name: punctual-service
    metrics_path: /metrics
    static_configs:
      - targets: ["127.0.0.1:9464"]
