# punctual-service configuration (example). Run from the repository root:
#   build/bin/punctual-service --config deploy/service.yaml
# Every flag of `punctual-service --help` overrides the matching value here (database,
# domain, QoS profiles, min history, tolerance, TMO policy, log level). Unknown keys are
# errors, so a misspelt setting never falls back to its default silently. Relative paths
# are relative to this file's folder.

database:
  # libpq connection string or postgresql:// URI. Empty: libpq defaults and the PG*
  # environment variables (PGHOST, PGPORT, PGDATABASE, PGUSER, PGPASSWORD).
  conninfo: ""
  connect_timeout_s: 5
  application_name: punctual-service

dds:
  domain_id: 0
  profiles_file: qos/punctual_profiles.xml
  # punctual_participant: default transports (UDPv4 + shared memory);
  # punctual_participant_local: loopback UDPv4 only (one machine).
  participant_profile: punctual_participant
  partition: ""
  name: punctual-service
  # dispatch_thread: events are handled on one service thread, in arrival order.
  # inline: on the DDS listener thread (lowest latency).
  delivery: dispatch_thread

prediction:
  # Matching main-history records needed before PREDICTION mode (LEARNING below it).
  min_history: 10
  # TMO, the reserve for moving obstacles met on the way out:
  #   fixed:    tmo_per_moving_obstacle_s for each one;
  #   observed: the avoidance time the robot reported for them.
  tmo_policy: fixed
  tmo_per_moving_obstacle_s: 2.0

matching:
  # Stations given by coordinates only match history records within this distance, metres.
  # Named stations match by name.
  tolerance_m: 0.25

logging:
  level: info   # trace, debug, info, warn, error

environments:
  - id: warehouse-a
    time_zone: Europe/Lisbon     # peak-hour windows are local times
    history_capacity: 1000       # main-history records kept (paper V: 1000 is enough)
    auxiliary:
      enabled: false             # a fleet manager can switch it at run time over DDS
      criterion: latest_n        # none, latest_n, all, time_window
      latest_n: 5
  - id: warehouse-b
    time_zone: UTC
    history_capacity: 1000
    auxiliary:
      enabled: true
      criterion: time_window     # the morning peak on weekdays
      window:
        start: "07:00"
        end: "09:30"
        weekdays: [mon, tue, wed, thu, fri]

engine:
  max_string_length: 64   # longest id or name accepted (the IDL bound)
  remembered_tasks: 4096  # ended tasks kept in memory to recognise replays cheaply
  held_events: 256        # out-of-order events kept in case their predecessor arrives
