# punctual-service configuration for the demo's simulated warehouse (deploy/demo-inner.sh;
# sim_fleet/scenarios/warehouse.yaml). The simulation connects to it with the same file
# (punctual-sim --service-config deploy/demo-service.yaml). Relative paths are relative to
# this file's folder. See deploy/service.yaml for every setting.

database:
  conninfo: ""            # the PG* variables of the demo's throwaway cluster (+ --database)
  connect_timeout_s: 5
  application_name: punctual-service-demo

dds:
  domain_id: 42
  profiles_file: qos/punctual_profiles.xml
  participant_profile: punctual_participant_local   # one machine: loopback only
  partition: punctual-demo
  name: punctual-service-demo
  delivery: dispatch_thread

prediction:
  # The warehouse has 100 routes (20 docks x 5 goals) and a main-history record needs a
  # task that met no unknown obstacle: with 3 records a route predicts within the demo.
  min_history: 3
  tmo_policy: fixed
  tmo_per_moving_obstacle_s: 2.0

# Early warnings: each running task's P(miss), shown by punctual-dashboard.
early_warning:
  enabled: true
  risk_threshold: 0.7
  min_interval_s: 1.0

matching:
  tolerance_m: 0.25

logging:
  level: info

metrics:
  listen: 127.0.0.1:9464   # /metrics, /livez, /readyz (deploy/prometheus/ scrapes it)

environments:
  - id: warehouse-a
    time_zone: Europe/Lisbon
    history_capacity: 1000
    auxiliary:
      enabled: false
      criterion: latest_n
      latest_n: 5
  # The simulator's paper room (sim_fleet/scenarios/paper_c1.yaml), for trying the pieces:
  # punctual-sim paper_c1 --service-config with this file.
  - id: paper-room-c1
    time_zone: UTC
    history_capacity: 1000
