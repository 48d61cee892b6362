# Alert rules for punctual-service's metrics (service/metrics/.../PrometheusMetrics.hpp).
# Checked by `promtool check rules` and unit-tested by `promtool test rules
# punctual-alerts.test.yml` (ctest: deploy.prometheus.*). Thresholds are starting points:
# tune them to the fleet.
groups:
  - name: punctual
    rules:
      - alert: PunctualServiceDown
        expr: up{job="punctual-service"} == 0
        for: 1m
        labels:
          severity: critical
        annotations:
          summary: "punctual-service {{ $labels.instance }} is not answering scrapes"
          description: "No prediction is published while it is down; robots' tasks go unpredicted."

      - alert: PunctualPredictedMissRateHigh
        # Share of PREDICTION-mode verdicts that are MISS over 15 minutes, with enough of them.
        expr: |
          (
            sum by (environment) (increase(punctual_predictions_total{verdict="miss"}[15m]))
            /
            sum by (environment) (increase(punctual_predictions_total{verdict=~"meet|miss"}[15m]))
          ) > 0.3
          and
          sum by (environment) (increase(punctual_predictions_total{verdict=~"meet|miss"}[15m])) >= 10
        for: 5m
        labels:
          severity: warning
        annotations:
          summary: "{{ $labels.environment }}: {{ $value | humanizePercentage }} of predictions say MISS"
          description: "Many tasks are predicted to miss their deadline: the fleet is overloaded, deadlines are too tight, or the environment changed."

      - alert: PunctualCorrectRateDropping
        # Judged predictions that were right over the last hour, with at least 20 judged.
        expr: |
          (
            sum by (environment) (increase(punctual_predictions_correct_total[1h]))
            /
            sum by (environment) (increase(punctual_predictions_judged_total[1h]))
          ) < 0.7
          and
          sum by (environment) (increase(punctual_predictions_judged_total[1h])) >= 20
        for: 10m
        labels:
          severity: warning
        annotations:
          summary: "{{ $labels.environment }}: only {{ $value | humanizePercentage }} of judged predictions right in the last hour"
          description: "The history no longer describes the environment (new obstacles, a changed layout): consider the auxiliary mechanism (environments[].auxiliary) or a fresh history."

      - alert: PunctualRejectedInput
        # Bad input: any rejection but those held for their order (applied when what they
        # follow arrives).
        expr: |
          sum by (environment, reason) (
            increase(punctual_events_rejected_total{reason!~"unknown_task|out_of_order"}[10m])
          ) > 0
        for: 0m
        labels:
          severity: warning
        annotations:
          summary: "{{ $labels.environment }}: input rejected ({{ $labels.reason }})"
          description: "An agent or a participant on the bus sends malformed events; the service logs each with its task and field (event=rejected)."

      - alert: PunctualStoreQueueGrowing
        # Writes waiting for PostgreSQL keep piling up (PostgreSQL away or too slow).
        expr: |
          punctual_store_queue_depth > 100
          and
          delta(punctual_store_queue_depth[10m]) > 0
        for: 10m
        labels:
          severity: warning
        annotations:
          summary: "{{ $value }} writes waiting for PostgreSQL and growing"
          description: "The service goes on predicting from memory and keeps every write in its journal; check PostgreSQL and the disk of store.journal_dir."

      - alert: PunctualStoreDown
        expr: punctual_store_up == 0
        for: 2m
        labels:
          severity: critical
        annotations:
          summary: "punctual-service cannot write to PostgreSQL"
          description: "Writes are retried with backoff and kept in the journal; nothing is lost while the journal's disk has room."
