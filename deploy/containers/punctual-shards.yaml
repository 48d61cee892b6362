# The stack sharded by environment for `podman kube play` (README "Scaling", topology (c)),
# played instead of punctual-stack.yaml: one punctual-service pod per environment
# (--environments), each receiving only its environment's DDS partitions
# (<partition>/env/<id>) and writing its own rows into one shared PostgreSQL (one database
# per shard works too: a --database of its own), each with its own journal; two Fast DDS
# discovery servers (ids 0 and 1); a monitor and the dashboard reading every environment
# (--environments '*'). Fleets and agents join with their environment (punctual-sim takes its
# scenario's environment with --environment, punctual-agent --environment <id>); unsharded
# pieces do not see these. A shard gets a hot standby as in punctual-ha.yaml: a second pod
# with the same --environments, both with --standby.
# Images: deploy/containers/build-images.sh. Change POSTGRES_PASSWORD / PGPASSWORD (all).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: punctual-shards-pgdata
spec:
  accessModes: [ReadWriteOnce]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: punctual-shards-journal-c1
spec:
  accessModes: [ReadWriteOnce]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: punctual-shards-journal-wa
spec:
  accessModes: [ReadWriteOnce]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: v1
kind: Pod
metadata:
  name: punctual-postgres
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
        claimName: punctual-shards-pgdata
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
  name: punctual-service-c1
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
        - --database=host=punctual-postgres dbname=punctual user=punctual
        - --database-start-wait=120
        - --environments=paper-room-c1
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
        claimName: punctual-shards-journal-c1
---
apiVersion: v1
kind: Pod
metadata:
  name: punctual-service-wa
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
        - --database=host=punctual-postgres dbname=punctual user=punctual
        - --database-start-wait=120
        - --environments=warehouse-a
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
        claimName: punctual-shards-journal-wa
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
      command: ["punctual-monitor", "--log", "--participant-profile=punctual_participant_container",
                "--environments=*"]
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
                "--participant-profile=punctual_participant_container",
                "--environments=*"]
      env:
        - name: ROS_DISCOVERY_SERVER
          value: punctual-discovery-0:11811;punctual-discovery-1:11811
      ports:
        - containerPort: 8090
          hostIP: 127.0.0.1
          hostPort: 8090
          protocol: TCP
