# The Zenoh bridge to the robot, and the Zenoh router that the robot's perception and
# actuation processes and the bridge connect to (tcp/robopool-zenoh:7447).  The bridge plans
# through the REST API (robopool-api).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: robopool-zenoh
  labels:
    app.kubernetes.io/name: robopool
    app.kubernetes.io/component: zenoh
spec:
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: robopool
      app.kubernetes.io/component: zenoh
  template:
    metadata:
      labels:
        app.kubernetes.io/name: robopool
        app.kubernetes.io/component: zenoh
    spec:
      containers:
        - name: zenoh
          image: eclipse/zenoh:1.10.2
          ports:
            - name: zenoh
              containerPort: 7447
          resources:
            requests:
              cpu: 100m
              memory: 128Mi
---
apiVersion: v1
kind: Service
metadata:
  name: robopool-zenoh
  labels:
    app.kubernetes.io/name: robopool
    app.kubernetes.io/component: zenoh
spec:
  selector:
    app.kubernetes.io/name: robopool
    app.kubernetes.io/component: zenoh
  ports:
    - name: zenoh
      port: 7447
      targetPort: zenoh
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: robopool-bridge
  labels:
    app.kubernetes.io/name: robopool
    app.kubernetes.io/component: bridge
spec:
  replicas: 1  # one bridge per table: two would both command the robot
  strategy:
    type: Recreate
  selector:
    matchLabels:
      app.kubernetes.io/name: robopool
      app.kubernetes.io/component: bridge
  template:
    metadata:
      labels:
        app.kubernetes.io/name: robopool
        app.kubernetes.io/component: bridge
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
      containers:
        - name: bridge
          image: robopool:0.1.0
          args: ["bridge"]
          env:
            - name: ROBOPOOL_ZENOH_MODE
              value: client
            - name: ROBOPOOL_ZENOH_CONNECT
              value: tcp/robopool-zenoh:7447
            - name: ROBOPOOL_ZENOH_MULTICAST_SCOUTING
              value: "false"
            - name: ROBOPOOL_BRIDGE_PLANNER
              value: http://robopool-api
            - name: ROBOPOOL_BRIDGE_TABLE
              value: default
            - name: ROBOPOOL_API_TOKEN
              valueFrom:
                secretKeyRef:
                  name: robopool-secrets
                  key: api-token
          resources:
            requests:
              cpu: 100m
              memory: 256Mi
            limits:
              memory: 512Mi
