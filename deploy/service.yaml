# punctual-service configuration (example). Run from the repository root:
#   build/bin/punctual-service --config deploy/service.yaml
# Every flag of `punctual-service --help` overrides the matching value here (database,
# domain, QoS profiles, min history, tolerance, TMO policy, predictor, risk thresholds,
# early warnings, log level). Unknown keys are
# errors, so a misspelt setting never falls back to its default silently, and so is a key
# given twice in one mapping (an override appended at the end would otherwise be ignored).
# Relative paths are relative to this file's folder. `punctual-service --config FILE
# --check-config` runs every check of the start short of connecting to PostgreSQL and DDS.

database:
  # libpq connection string or postgresql:// URI. Empty: libpq defaults and the PG*
  # environment variables (PGHOST, PGPORT, PGDATABASE, PGUSER, PGPASSWORD). Its syntax is
  # checked at start and by --check-config (PQconninfoParse), before any connection.
  conninfo: ""
  connect_timeout_s: 5
  application_name: punctual-service
  # Seconds to wait for PostgreSQL at start, retrying every second (0: fail at once). A
  # service restarted during an outage waits here, then replays its journal.
  # Flag: --database-start-wait.
  start_wait_s: 60

service:
  # true: start as the hot standby of the instance that leads the same environments (a
  # PostgreSQL advisory lock per environment), following its outputs, and take over when it
  # dies; also --standby. false: lead at start; refused when another instance leads them.
  # With PostgreSQL failover, list every server in the conninfo:
  #   "host=db1,db2 port=5432,5432 dbname=punctual target_session_attrs=read-write"
  # README, "High availability".
  standby: false

store:
  # true: every write is applied in memory, appended to the journal and written to
  # PostgreSQL by a writer thread behind the event path, retried with backoff while
  # PostgreSQL is away (a prediction never waits for a write; nothing is lost while
  # PostgreSQL is down). false: each write waits for PostgreSQL, and fails while it is away.
  write_behind: true
  # The journal's folder; one service per folder (locked). Empty: $STATE_DIRECTORY
  # (systemd StateDirectory=), else /var/tmp, then punctual-journal/<application_name>-
  # <hash of the conninfo>. Flag: --journal-dir.
  journal_dir: ""
  # Ended tasks kept in memory beside the open ones (replays of their events recognised).
  remembered_tasks: 20000
  # Journal entries held in memory while PostgreSQL is away; beyond, the journal file on
  # disk is the queue (bounded only by the disk: a full disk fails the write, logged).
  max_queued: 200000
  # Most journal entries written to PostgreSQL at once: one pipeline (one round trip, one
  # transaction). 1: each entry on its own.
  batch_max: 64
  # Retention of the tasks table (each task's row from start to outcome; not the histories
  # the predictions are made from, which keep their capacity): tasks recorded more than
  # retention_days days ago are removed, a daily partition at a time, every
  # retention_interval_s seconds and at start. Unset: every task is kept. retention_detach:
  # true detaches old partitions (tables tasks_YYYYMMDD, to archive) instead of dropping
  # them. Once by hand: punctual-history retention --days N.
  # retention_days: 30
  retention_interval_s: 3600
  retention_detach: false
  # Retention of the auxiliary history (the records of the obstacle effect per trip, home to
  # goal, that the auxiliary criteria read; schema/README.md, "Retention of the auxiliary
  # history"). Both unset (the default): every record is kept, as the paper does.
  # auxiliary_retention_days: records whose started_at (the robots' clock: a simulation
  # whose clock starts at 0 is in 1970) is more than N days old are removed, at start and
  # every retention_interval_s. auxiliary_max_per_trip: each trip keeps its latest K records
  # (started_at, then task id): in memory at every insert, in PostgreSQL at each pass; the
  # start is refused when a latest_n criterion (or an auto candidate) asks for more than K.
  # Counted in punctual_auxiliary_records_removed_total. Once by hand:
  # punctual-history retention --auxiliary-days N --auxiliary-max-per-trip K.
  # auxiliary_retention_days: 365
  # auxiliary_max_per_trip: 200

dds:
  domain_id: 0
  profiles_file: qos/punctual_profiles.xml
  # punctual_participant: default transports (UDPv4 + shared memory);
  # punctual_participant_local: loopback UDPv4 only (one machine).
  participant_profile: punctual_participant
  # Every Punctual piece (service, agents, sim, monitor) uses the partition "punctual" unless
  # told otherwise; "" is DDS's default partition, shared with every other DDS application.
  # Give each site or test bench its own partition (or domain) on a shared network.
  partition: punctual
  name: punctual-service
  # Shards by environment (README "Sites and shards"): the environments this instance owns.
  # Their traffic is in <partition>/env/<id> (robots' under it); the instance never receives
  # another environment's samples and refuses a task whose environment is not its writer's
  # partition's. Empty (the default): the unsharded <partition> and <partition>/robot/*.
  # Agents then need --environment <id>; dashboards and monitors --environments '*'.
  # Flag: --environments wh-north,wh-south.
  environments: []
  # Fast DDS discovery servers (fast-discovery-server / `fastdds discovery`, package
  # fastdds-tools) where multicast does not cross subnets: the participant is their client.
  # Server i of the list must be started with `-i i`; two for redundancy. Every piece needs
  # the same list (--discovery on each). Empty (the default): multicast discovery.
  # Flag: --discovery udp://10.0.0.1:11811,udp://10.0.0.2:11811.
  # IPv6 in brackets, quoted in YAML: ['udp://[2001:db8::1]:11811', udp://10.0.0.2:11811]
  # (no zone ids, so no link-local addresses); IPv6 servers get a UDPv6 transport.
  discovery: []
  # dispatch_thread: events are handled on one service thread, in arrival order.
  # inline: on the DDS listener thread (lowest latency).
  delivery: dispatch_thread
  # DDS Security (deploy/security/README.md): authentication, access control, encryption.
  # Off when absent. A make-pki.sh directory and this participant's name in it; each path
  # (identity_ca, identity_certificate, private_key, permissions_ca, governance,
  # permissions) may also be given on its own. Flags: --security-dir, --security-identity.
  # security:
  #   directory: /etc/punctual/pki
  #   identity: service

# The fleet manager's AuxiliaryCommand topic, which switches an environment's auxiliary
# mechanism at run time. Off by default: without DDS Security any participant on the domain
# could publish one. When off, a command is refused, counted in rejected_messages and logged
# (once a minute per sender). Estimate requests are answered either way (they change nothing).
commands:
  enabled: false

prediction:
  # Matching main-history records needed before PREDICTION mode (LEARNING below it).
  min_history: 10
  # TMO, the reserve for moving obstacles met on the way out:
  #   fixed:    tmo_per_moving_obstacle_s for each one;
  #   observed: the avoidance time the robot reported for them.
  tmo_policy: fixed
  tmo_per_moving_obstacle_s: 2.0
  # Who decides the published verdict:
  #   paper:       formula (1) of the paper, exactly as published (the default);
  #   probability: MISS when P(miss) >= probability.risk_threshold (needs min_history >= 2).
  # Either way every prediction carries the formula's terms and its own verdict
  # (formula_verdict), and P(miss) once the route has 2 records.
  predictor: paper
  # When a task's route history is read:
  #   task_start: the paper's; each task is predicted from the history as it was when the
  #               task started (the default);
  #   goal:       at the goal; records of tasks that finished while it ran count too.
  history_read: task_start

# P(miss): the return leg as a Normal around the formula's estimate, spread from the
# route's history (used by the probability predictor and the early warning).
probability:
  risk_threshold: 0.5          # probability predictor: MISS when P(miss) >= this, (0, 1)
  min_sigma_s: 0.25            # floor of the predictive spread, seconds
  obstacle_sigma_s: 4.0        # extra spread per unknown obstacle met, seconds
  condition_on_outbound: true  # a slow way out predicts a slow way back (no obstacle met)
  condition_on_velocity: false # obstacles met: scale the way back by history / outbound velocity

# Early warnings: the running task's P(miss) on the punctual_early_warning topic, from
# TaskProgress (the share of the leg done is the agent's leg_progress when it reports one,
# else the pose on the straight line between the stations), before the goal and on the way
# back.
early_warning:
  enabled: false
  risk_threshold: 0.7   # `warning` is true when P(miss) >= this, (0, 1); above the verdict's 0.5,
                        # since a warning before the goal is acted on long before the deadline
  min_interval_s: 1.0   # at most one per task per this much robot time, seconds

matching:
  # Stations given by coordinates only match history records within this distance, metres.
  # Named stations match by name.
  tolerance_m: 0.25

logging:
  level: info   # trace, debug, info, warn, error

# HTTP endpoints for operators: /metrics (Prometheus text; deploy/prometheus/ has a scrape
# configuration and alert rules), /livez and /readyz (503 with the reason while starting,
# or while PostgreSQL does not answer). HOST:PORT (IPv4, localhost or [IPv6]); empty or
# absent: off. --metrics-listen overrides it.
metrics:
  listen: ""    # e.g. 127.0.0.1:9464

environments:
  - id: warehouse-a
    time_zone: Europe/Lisbon     # peak-hour windows are local times
    history_capacity: 1000       # main-history records kept (paper V: 1000 is enough)
    # What history_capacity bounds:
    #   environment: all routes together, the paper's single history (the default); a busy
    #                route then evicts the oldest records of the quiet ones;
    #   route:       each route keeps up to history_capacity records of its own. Use it
    #                when an environment has several routes.
    history_capacity_scope: route
    auxiliary:
      mode: manual               # manual (the default: this file and commands) or auto
      enabled: false             # a fleet manager can switch it at run time over DDS
      # With enabled: true one of latest_n, all, time_window (none is refused then);
      # with enabled: false the criterion is what a command that turns it on would use.
      criterion: latest_n
      latest_n: 5
  - id: warehouse-b
    time_zone: UTC
    history_capacity: 1000
    auxiliary:
      enabled: true
      criterion: time_window     # the morning peak on weekdays
      # Local times HH:MM, to the minute: the start is inclusive, the end is exclusive
      # (07:00 to 09:30 takes tasks started 07:00:00 to 09:29:59, not 09:30). start > end
      # wraps midnight; start == end is the whole day.
      window:
        start: "07:00"
        end: "09:30"
        weekdays: [mon, tue, wed, thu, fri]
  - id: warehouse-c
    time_zone: UTC
    history_capacity: 1000
    auxiliary:
      # auto: the service turns the mechanism on when the formula alone has been wrong
      # enable_after_wrong times in the latest `window` judged tasks and a candidate would
      # have done better on them; it picks the candidate that would have been right most
      # often, and turns the mechanism off again when none beats the formula alone.
      # A fleet manager's command switches the environment back to manual mode.
      mode: auto
      auto:
        window: 20
        enable_after_wrong: 3
        candidates:              # none listed: latest_n 5 and all
          - criterion: latest_n
            latest_n: 5
          - criterion: all
  # The simulator's paper room (sim_fleet/scenarios/paper_c1.yaml), for trying the pieces:
  # punctual-sim paper_c1 --service-config with this file.
  - id: paper-room-c1
    time_zone: UTC
    history_capacity: 1000

# Physical plausibility of what robots report. A finite value beyond a bound is rejected
# at the wire like a NaN (logged with the field and what was wrong, counted in the summary's
# rejected_messages); robot agents refuse such a line before publishing it. Each bound may
# be raised up to its ceiling (times 1e9 s, coordinates 1e8 m, speeds 1e4 m/s, counts
# 1000000), which is what the store accepts.
plausibility:
  # Longest duration: deadlines, CET, PT, TT, elapsed and avoidance times, seconds.
  # 11.6 days: no task runs that long, and a clock in milliseconds gives 1000x too much.
  max_time_s: 1000000
  # Largest |x| and |y| of a position in a map frame, metres: 100 km covers any site.
  max_abs_coordinate_m: 100000
  # Highest speed, m/s (72 km/h; warehouse robots and forklifts move at 1 to 5 m/s).
  max_speed_mps: 20
  # Most obstacles in one count or list: the wire's 256 known obstacles per task (and at
  # most 128 unknown-obstacle entries, so a leg cannot count more from a complete report).
  max_obstacle_count: 256

engine:
  max_string_length: 64   # longest id or name accepted, 1..64 (the wire limit of ids, idl/README.md)
  remembered_tasks: 4096  # ended tasks kept in memory to recognise replays cheaply
  held_events: 256        # out-of-order events kept in case their predecessor arrives
  # Robot-clock seconds a task waits for its finish once the robot's next task started
  # (the finish may still be repaired on its topic); then it is abandoned. 0: at once.
  replaced_grace_s: 5.0
  # Seconds a restarted service waits for the goal of a resumed task whose finish came
  # first (a restart receives each robot's latest events again, on separate topics); the
  # goal coming is predicted and the task booked with it, else booked without a
  # prediction. 0: booked at once.
  resumed_goal_grace_s: 5.0
  # false (the default): a TaskStarted or AuxiliaryCommand naming an environment that is not
  # listed under environments is refused (logged, counted under environment "*"), so that a
  # typo in an agent's configuration never creates an environment with a history of its own.
  # true: such an environment is created on first use with default settings.
  accept_unknown_environments: false
  # At most one summary per environment per this many seconds (a flood of events gives a
  # few summaries a second and a last one when it ends, its counts exact). 0: after every event.
  summary_min_interval_s: 0.25
  # Warning lines per second for rejections of one kind and field; the others are counted
  # in one "event=rejected_suppressed ... count=K" line per second.
  rejection_log_per_s: 10
