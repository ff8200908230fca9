# The REST API and dashboard.  One replica: plans, observations and opponent models live in
# one SQLite file (WAL) on the volume below, and SQLite has one writer; "Recreate" never runs
# two pods on the file at once.  Plans run on the Ray cluster of raycluster.yaml.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: robopool-data
  labels:
    app.kubernetes.io/name: robopool
    app.kubernetes.io/component: api
spec:
  accessModes: ["ReadWriteOnce"]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: robopool-api
  labels:
    app.kubernetes.io/name: robopool
    app.kubernetes.io/component: api
spec:
  replicas: 1
  strategy:
    type: Recreate
  selector:
    matchLabels:
      app.kubernetes.io/name: robopool
      app.kubernetes.io/component: api
  template:
    metadata:
      labels:
        app.kubernetes.io/name: robopool
        app.kubernetes.io/component: api
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        fsGroup: 10001
      containers:
        - name: api
          image: robopool:0.1.0
          args: ["serve", "--host", "0.0.0.0", "--port", "8000"]
          ports:
            - name: http
              containerPort: 8000
          env:
            - name: ROBOPOOL_DATA_DIR
              value: /data
            - name: ROBOPOOL_BACKEND
              value: ray
            - name: ROBOPOOL_RAY_ADDRESS
              value: robopool-head-svc:6379
            - name: ROBOPOOL_MAX_CONCURRENT_PLANS
              value: "4"
            - name: ROBOPOOL_API_TOKEN
              valueFrom:
                secretKeyRef:
                  name: robopool-secrets
                  key: api-token
            - name: RAY_AUTH_MODE
              value: token
            - name: RAY_AUTH_TOKEN
              valueFrom:
                secretKeyRef:
                  name: robopool-secrets
                  key: ray-auth-token
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 10
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            initialDelaySeconds: 20
            periodSeconds: 20
          resources:
            requests:
              cpu: 500m
              memory: 1Gi
            limits:
              memory: 2Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: robopool-data
---
apiVersion: v1
kind: Service
metadata:
  name: robopool-api
  labels:
    app.kubernetes.io/name: robopool
    app.kubernetes.io/component: api
spec:
  selector:
    app.kubernetes.io/name: robopool
    app.kubernetes.io/component: api
  ports:
    - name: http
      port: 80
      targetPort: http
