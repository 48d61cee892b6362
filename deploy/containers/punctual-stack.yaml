# The Punctual stack for `podman kube play` (README, "Running in containers"), also a
# starting point for a Kubernetes cluster: PostgreSQL with a volume, a Fast DDS discovery
# server, punctual-service with its configuration and QoS profiles mounted from the
# ConfigMap punctual-config (deploy/containers/configmap.sh makes it from deploy/service.yaml
# and deploy/qos/punctual_profiles.xml), and punctual-monitor. Every pod has its own address;
# DDS participants find each other through the discovery server (ROS_DISCOVERY_SERVER), so
# fleets on other hosts join by reaching punctual-discovery:11811 (UDP), without multicast.
# Images: deploy/containers/build-images.sh. Change POSTGRES_PASSWORD / PGPASSWORD (both).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: punctual-pgdata
spec:
  accessModes: [ReadWriteOnce]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: punctual-journal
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
        claimName: punctual-pgdata
---
apiVersion: v1
kind: Pod
metadata:
  name: punctual-discovery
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
  name: punctual-service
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
      env:
        - name: PGPASSWORD
          value: change-me
        - name: ROS_DISCOVERY_SERVER
          value: punctual-discovery:11811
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
        claimName: punctual-journal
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
          value: punctual-discovery:11811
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
      # The web page on port 8090 of the pod (published on the host's 127.0.0.1 only).
      command: ["punctual-dashboard", "--listen=0.0.0.0:8090",
                "--participant-profile=punctual_participant_container"]
      env:
        - name: ROS_DISCOVERY_SERVER
          value: punctual-discovery:11811
      ports:
        - containerPort: 8090
          hostIP: 127.0.0.1
          hostPort: 8090
          protocol: TCP
