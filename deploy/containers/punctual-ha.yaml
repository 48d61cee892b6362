# The hot-standby stack for `podman kube play` (README "Scaling", topology (b)), played
# instead of punctual-stack.yaml: two punctual-service pods for the same environments, each
# started with --standby (whichever takes the PostgreSQL advisory lock first leads, the other
# follows it; a pod restarted while the other leads stands by), each with its own journal;
# PostgreSQL primary (punctual-postgres-1, synchronous replication) and its streaming hot
# standby (punctual-postgres-2, made with pg_basebackup -R on its first start), which the
# services reach through a multi-host conninfo with target_session_attrs=read-write; two Fast
# DDS discovery servers (ids 0 and 1: either alone keeps discovery going); a monitor and the
# dashboard. Promotion is by hand here: `podman exec punctual-postgres-2-postgres psql -U
# punctual -d punctual -c 'SELECT pg_promote()'` (pg_auto_failover or Patroni do it
# themselves: README "High availability"); do not start the old primary again as a primary.
# With synchronous replication a commit waits for the standby: while punctual-postgres-2 is
# down the services' writes wait in their journals.
# Images: deploy/containers/build-images.sh. Change POSTGRES_PASSWORD / PGPASSWORD (all).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: punctual-ha-pgdata-1
spec:
  accessModes: [ReadWriteOnce]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: punctual-ha-pgdata-2
spec:
  accessModes: [ReadWriteOnce]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: punctual-ha-journal-a
spec:
  accessModes: [ReadWriteOnce]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: punctual-ha-journal-b
spec:
  accessModes: [ReadWriteOnce]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: v1
kind: Pod
metadata:
  name: punctual-postgres-1
  labels:
    app: punctual
spec:
  restartPolicy: Always
  containers:
    - name: postgres
      image: localhost/punctual-postgres:latest
      # A commit returns once the standby has it: a promotion loses nothing acknowledged.
      args: ["-c", "synchronous_standby_names=*"]
      env:
        - name: POSTGRES_PASSWORD
          value: change-me
      livenessProbe:
        exec:
          command: ["/usr/lib/postgresql/15/bin/pg_isready", "-q", "-h", "127.0.0.1"]
        initialDelaySeconds: 10
        periodSeconds: 10
        # The check forks a few processes: 1 s (the default) is too short on a busy host.
        timeoutSeconds: 10
      volumeMounts:
        - name: pgdata
          mountPath: /var/lib/postgresql/data
  volumes:
    - name: pgdata
      persistentVolumeClaim:
        claimName: punctual-ha-pgdata-1
---
apiVersion: v1
kind: Pod
metadata:
  name: punctual-postgres-2
  labels:
    app: punctual
spec:
  restartPolicy: Always
  containers:
    - name: postgres
      image: localhost/punctual-postgres:latest
      env:
        - name: POSTGRES_PASSWORD
          value: change-me
        # First start: pg_basebackup -R from the primary, then stream from it.
        - name: POSTGRES_PRIMARY_HOST
          value: punctual-postgres-1
      livenessProbe:
        exec:
          command: ["/usr/lib/postgresql/15/bin/pg_isready", "-q", "-h", "127.0.0.1"]
        initialDelaySeconds: 10
        periodSeconds: 10
        # The check forks a few processes: 1 s (the default) is too short on a busy host.
        timeoutSeconds: 10
      volumeMounts:
        - name: pgdata
          mountPath: /var/lib/postgresql/data
  volumes:
    - name: pgdata
      persistentVolumeClaim:
        claimName: punctual-ha-pgdata-2
---
apiVersion: v1
kind: Pod
metadata:
  name: punctual-discovery-0
  labels:
    app: punctual
spec:
  restartPolicy: Always
  containers:
    - name: discovery
      image: localhost/punctual:latest
      command: ["fast-discovery-server", "-i", "0", "-p", "11811"]
      ports:
        - containerPort: 11811
          protocol: UDP
---
apiVersion: v1
kind: Pod
metadata:
  name: punctual-discovery-1
  labels:
    app: punctual
spec:
  restartPolicy: Always
  containers:
    - name: discovery
      image: localhost/punctual:latest
      command: ["fast-discovery-server", "-i", "1", "-p", "11811"]
      # The host's UDP 11811 forwards to server 0; 11812 to this one.
      ports:
        - containerPort: 11811
          hostPort: 11812
          protocol: UDP
---
apiVersion: v1
kind: Pod
metadata:
  name: punctual-service-a
  labels:
    app: punctual
spec:
  restartPolicy: Always
  containers:
    - name: service
      image: localhost/punctual:latest
      command:
        - punctual-service
        - --config=/etc/punctual/service.yaml
        - --qos-profiles=/etc/punctual/punctual_profiles.xml
        - --participant-profile=punctual_participant_container
        - --journal-dir=/var/lib/punctual/journal
        - --database=host=punctual-postgres-1,punctual-postgres-2 dbname=punctual user=punctual target_session_attrs=read-write
        - --database-start-wait=120
        - --standby
      env:
        - name: PGPASSWORD
          value: change-me
        # Server i of the list is the one started with -i i.
        - name: ROS_DISCOVERY_SERVER
          value: punctual-discovery-0:11811;punctual-discovery-1:11811
      livenessProbe:
        exec:
          command: ["punctual-healthcheck"]
        initialDelaySeconds: 60
        periodSeconds: 10
        # The check forks a few processes: 1 s (the default) is too short on a busy host.
        timeoutSeconds: 10
      volumeMounts:
        - name: config
          mountPath: /etc/punctual
          readOnly: true
        - name: journal
          mountPath: /var/lib/punctual/journal
  volumes:
    - name: config
      configMap:
        name: punctual-config
    - name: journal
      persistentVolumeClaim:
        claimName: punctual-ha-journal-a
---
apiVersion: v1
kind: Pod
metadata:
  name: punctual-service-b
  labels:
    app: punctual
spec:
  restartPolicy: Always
  containers:
    - name: service
      image: localhost/punctual:latest
      command:
        - punctual-service
        - --config=/etc/punctual/service.yaml
        - --qos-profiles=/etc/punctual/punctual_profiles.xml
        - --participant-profile=punctual_participant_container
        - --journal-dir=/var/lib/punctual/journal
        - --database=host=punctual-postgres-1,punctual-postgres-2 dbname=punctual user=punctual target_session_attrs=read-write
        - --database-start-wait=120
        - --standby
      env:
        - name: PGPASSWORD
          value: change-me
        - name: ROS_DISCOVERY_SERVER
          value: punctual-discovery-0:11811;punctual-discovery-1:11811
      livenessProbe:
        exec:
          command: ["punctual-healthcheck"]
        initialDelaySeconds: 60
        periodSeconds: 10
        # The check forks a few processes: 1 s (the default) is too short on a busy host.
        timeoutSeconds: 10
      volumeMounts:
        - name: config
          mountPath: /etc/punctual
          readOnly: true
        - name: journal
          mountPath: /var/lib/punctual/journal
  volumes:
    - name: config
      configMap:
        name: punctual-config
    - name: journal
      persistentVolumeClaim:
        claimName: punctual-ha-journal-b
---
apiVersion: v1
kind: Pod
metadata:
  name: punctual-monitor
  labels:
    app: punctual
spec:
  restartPolicy: Always
  containers:
    - name: monitor
      image: localhost/punctual:latest
      command: ["punctual-monitor", "--log", "--participant-profile=punctual_participant_container"]
      env:
        - name: ROS_DISCOVERY_SERVER
          value: punctual-discovery-0:11811;punctual-discovery-1:11811
---
apiVersion: v1
kind: Pod
metadata:
  name: punctual-dashboard
  labels:
    app: punctual
spec:
  restartPolicy: Always
  containers:
    - name: dashboard
      image: localhost/punctual:latest
      command: ["punctual-dashboard", "--listen=0.0.0.0:8090",
                "--participant-profile=punctual_participant_container"]
      env:
        - name: ROS_DISCOVERY_SERVER
          value: punctual-discovery-0:11811;punctual-discovery-1:11811
      ports:
        - containerPort: 8090
          hostIP: 127.0.0.1
          hostPort: 8090
          protocol: TCP
