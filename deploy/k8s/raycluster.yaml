# The Ray cluster the API plans on (KubeRay operator >= 1.1: apiVersion ray.io/v1).
# KubeRay makes the head reachable as the Service "robopool-head-svc" (port 6379).
# Ray's token authentication: head, workers and the API (a driver) read the same token from
# the Secret "robopool-secrets" (see docs/service.md).
apiVersion: ray.io/v1
kind: RayCluster
metadata:
  name: robopool
  labels:
    app.kubernetes.io/name: robopool
    app.kubernetes.io/component: ray
spec:
  rayVersion: "2.61.0"
  headGroupSpec:
    rayStartParams:
      num-cpus: "1"
      include-dashboard: "false"
      object-store-memory: "1000000000"
    template:
      metadata:
        labels:
          app.kubernetes.io/name: robopool
          app.kubernetes.io/component: ray-head
      spec:
        securityContext:
          runAsNonRoot: true
          runAsUser: 10001
        containers:
          - name: ray-head
            image: robopool:0.1.0
            env:
              - name: RAY_AUTH_MODE
                value: token
              - name: RAY_AUTH_TOKEN
                valueFrom:
                  secretKeyRef:
                    name: robopool-secrets
                    key: ray-auth-token
            ports:
              - name: gcs
                containerPort: 6379
              - name: client
                containerPort: 10001
            resources:
              requests:
                cpu: "1"
                memory: 3Gi
              limits:
                memory: 3Gi
            volumeMounts:
              - name: shm
                mountPath: /dev/shm
        volumes:
          - name: shm  # the object store: memory-backed, as docker's shm_size
            emptyDir:
              medium: Memory
              sizeLimit: 2Gi
  workerGroupSpecs:
    - groupName: workers
      replicas: 2
      minReplicas: 1
      maxReplicas: 40
      rayStartParams:
        object-store-memory: "1000000000"
      template:
        metadata:
          labels:
            app.kubernetes.io/name: robopool
            app.kubernetes.io/component: ray-worker
        spec:
          securityContext:
            runAsNonRoot: true
            runAsUser: 10001
          containers:
            - name: ray-worker
              image: robopool:0.1.0
              env:
                - name: RAY_AUTH_MODE
                  value: token
                - name: RAY_AUTH_TOKEN
                  valueFrom:
                    secretKeyRef:
                      name: robopool-secrets
                      key: ray-auth-token
              resources:
                requests:
                  cpu: "2"
                  memory: 3Gi
                limits:
                  cpu: "2"
                  memory: 3Gi
              volumeMounts:
                - name: shm
                  mountPath: /dev/shm
          volumes:
            - name: shm
              emptyDir:
                medium: Memory
                sizeLimit: 2Gi
