# Unit tests of punctual-alerts.yml: promtool test rules punctual-alerts.test.yml
# Each alert once firing and once (or more) rightly silent.
rule_files:
  - punctual-alerts.yml
evaluation_interval: 1m

tests:
  - name: service down
    interval: 1m
    input_series:
      - series: 'up{job="punctual-service",instance="127.0.0.1:9464"}'
        values: '1 1 0 0 0 0 0'
    alert_rule_test:
      - eval_time: 2m
        alertname: PunctualServiceDown
        exp_alerts: []
      - eval_time: 4m
        alertname: PunctualServiceDown
        exp_alerts:
          - exp_labels:
              severity: critical
              job: punctual-service
              instance: 127.0.0.1:9464
            exp_annotations:
              summary: "punctual-service 127.0.0.1:9464 is not answering scrapes"
              description: "No prediction is published while it is down; robots' tasks go unpredicted."

  - name: predicted-miss rate
    interval: 1m
    input_series:
      # wh-a: half of the verdicts MISS; wh-b: none; wh-c: LEARNING only.
      - series: 'punctual_predictions_total{environment="wh-a",predictor="paper",verdict="miss"}'
        values: '0+1x40'
      - series: 'punctual_predictions_total{environment="wh-a",predictor="paper",verdict="meet"}'
        values: '0+1x40'
      - series: 'punctual_predictions_total{environment="wh-b",predictor="paper",verdict="miss"}'
        values: '0+0x40'
      - series: 'punctual_predictions_total{environment="wh-b",predictor="paper",verdict="meet"}'
        values: '0+2x40'
      - series: 'punctual_predictions_total{environment="wh-c",predictor="paper",verdict="unknown"}'
        values: '0+5x40'
    alert_rule_test:
      - eval_time: 4m
        alertname: PunctualPredictedMissRateHigh
        exp_alerts: []  # too few verdicts yet
      - eval_time: 30m
        alertname: PunctualPredictedMissRateHigh
        exp_alerts:
          - exp_labels:
              severity: warning
              environment: wh-a
            exp_annotations:
              summary: "wh-a: 50% of predictions say MISS"
              description: "Many tasks are predicted to miss their deadline: the fleet is overloaded, deadlines are too tight, or the environment changed."

  - name: correct rate dropping
    interval: 1m
    input_series:
      # wh-a: one judged prediction in two right; wh-b: all right.
      - series: 'punctual_predictions_judged_total{environment="wh-a"}'
        values: '0+2x120'
      - series: 'punctual_predictions_correct_total{environment="wh-a"}'
        values: '0+1x120'
      - series: 'punctual_predictions_judged_total{environment="wh-b"}'
        values: '0+2x120'
      - series: 'punctual_predictions_correct_total{environment="wh-b"}'
        values: '0+2x120'
    alert_rule_test:
      - eval_time: 5m
        alertname: PunctualCorrectRateDropping
        exp_alerts: []  # fewer than 20 judged
      - eval_time: 90m
        alertname: PunctualCorrectRateDropping
        exp_alerts:
          - exp_labels:
              severity: warning
              environment: wh-a
            exp_annotations:
              summary: "wh-a: only 50% of judged predictions right in the last hour"
              description: "The history no longer describes the environment (new obstacles, a changed layout): consider the auxiliary mechanism (environments[].auxiliary) or a fresh history."

  - name: rejected input
    interval: 1m
    input_series:
      # One malformed event at 3m; a steady stream of held (early) events, not alerted.
      - series: 'punctual_events_rejected_total{environment="wh-a",reason="invalid_field"}'
        values: '0 0 0 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1'
      - series: 'punctual_events_rejected_total{environment="*",reason="unknown_task"}'
        values: '0+5x24'
    alert_rule_test:
      - eval_time: 5m
        alertname: PunctualRejectedInput
        exp_alerts:
          - exp_labels:
              severity: warning
              environment: wh-a
              reason: invalid_field
            exp_annotations:
              summary: "wh-a: input rejected (invalid_field)"
              description: "An agent or a participant on the bus sends malformed events; the service logs each with its task and field (event=rejected)."
      - eval_time: 20m
        alertname: PunctualRejectedInput
        exp_alerts: []  # nothing new for 10 minutes

  - name: store queue growing
    interval: 1m
    input_series:
      - series: 'punctual_store_queue_depth{job="punctual-service",instance="a:9464"}'
        values: '0+20x30'
      # High but draining: no alert.
      - series: 'punctual_store_queue_depth{job="punctual-service",instance="b:9464"}'
        values: '900-20x30'
    alert_rule_test:
      - eval_time: 10m
        alertname: PunctualStoreQueueGrowing
        exp_alerts: []  # not for 10 minutes yet
      - eval_time: 25m
        alertname: PunctualStoreQueueGrowing
        exp_alerts:
          - exp_labels:
              severity: warning
              job: punctual-service
              instance: a:9464
            exp_annotations:
              summary: "500 writes waiting for PostgreSQL and growing"
              description: "The service goes on predicting from memory and keeps every write in its journal; check PostgreSQL and the disk of store.journal_dir."

  - name: store down
    interval: 1m
    input_series:
      - series: 'punctual_store_up{job="punctual-service",instance="127.0.0.1:9464"}'
        values: '1 1 0 0 0 0 0 1 1'
    alert_rule_test:
      - eval_time: 3m
        alertname: PunctualStoreDown
        exp_alerts: []
      - eval_time: 5m
        alertname: PunctualStoreDown
        exp_alerts:
          - exp_labels:
              severity: critical
              job: punctual-service
              instance: 127.0.0.1:9464
            exp_annotations:
              summary: "punctual-service cannot write to PostgreSQL"
              description: "Writes are retried with backoff and kept in the journal; nothing is lost while the journal's disk has room."
      - eval_time: 8m
        alertname: PunctualStoreDown
        exp_alerts: []
