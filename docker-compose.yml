# robopool on one host: the API and dashboard, a Ray cluster (head + scalable workers), the
# Zenoh router and the bridge to the robot.  All robopool services run the one image built
# from the Dockerfile.
#
#   export ROBOPOOL_API_TOKEN=$(openssl rand -hex 32) RAY_AUTH_TOKEN=$(openssl rand -hex 32)
#   docker compose up --build --scale ray-worker=3
#
# See docs/service.md.
name: robopool

x-robopool: &robopool
  image: robopool:0.1.0
  build: .
  restart: unless-stopped

# Ray's token authentication: every node and every driver (the API) must agree.
x-ray-auth: &ray-auth
  RAY_AUTH_MODE: token
  RAY_AUTH_TOKEN: ${RAY_AUTH_TOKEN:?set RAY_AUTH_TOKEN, e.g. export RAY_AUTH_TOKEN=$(openssl rand -hex 32)}

services:
  api:
    <<: *robopool
    command: ["serve", "--host", "0.0.0.0", "--port", "8000"]
    environment:
      <<: *ray-auth
      ROBOPOOL_API_TOKEN: ${ROBOPOOL_API_TOKEN:?set ROBOPOOL_API_TOKEN, e.g. export ROBOPOOL_API_TOKEN=$(openssl rand -hex 32)}
      ROBOPOOL_DATA_DIR: /data
      ROBOPOOL_BACKEND: ray
      ROBOPOOL_RAY_ADDRESS: ray-head:6379
      ROBOPOOL_MAX_CONCURRENT_PLANS: "4"
    ports:
      - "127.0.0.1:8000:8000"
    volumes:
      - robopool-data:/data
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/readyz', timeout=2)"]
      interval: 10s
      timeout: 5s
      retries: 6
      start_period: 30s
    depends_on:
      ray-head:
        condition: service_healthy

  ray-head:
    <<: *robopool
    entrypoint: ["ray", "start", "--head", "--port=6379", "--num-cpus=1", "--include-dashboard=false",
                 "--object-store-memory=1000000000", "--block"]
    environment:
      <<: *ray-auth
    shm_size: "2gb"  # Ray's object store lives in /dev/shm
    healthcheck:
      test: ["CMD", "ray", "health-check", "--address", "127.0.0.1:6379"]
      interval: 5s
      timeout: 5s
      retries: 12
      start_period: 10s

  ray-worker:
    <<: *robopool
    entrypoint: ["ray", "start", "--address=ray-head:6379", "--object-store-memory=1000000000", "--block"]
    environment:
      <<: *ray-auth
    shm_size: "2gb"
    deploy:
      replicas: 2  # docker compose up --scale ray-worker=N
    depends_on:
      ray-head:
        condition: service_healthy

  zenoh:
    image: eclipse/zenoh:1.10.2  # the router; same Zenoh version as the eclipse-zenoh package
    restart: unless-stopped
    ports:
      - "127.0.0.1:7447:7447"  # robots and cameras connect here: tcp/<host>:7447

  bridge:
    <<: *robopool
    command: ["bridge"]
    environment:
      ROBOPOOL_API_TOKEN: ${ROBOPOOL_API_TOKEN:?set ROBOPOOL_API_TOKEN}
      ROBOPOOL_ZENOH_MODE: client
      ROBOPOOL_ZENOH_CONNECT: tcp/zenoh:7447
      ROBOPOOL_ZENOH_MULTICAST_SCOUTING: "false"
      ROBOPOOL_BRIDGE_PLANNER: http://api:8000
      ROBOPOOL_BRIDGE_TABLE: default
    depends_on:
      zenoh:
        condition: service_started
      api:
        condition: service_healthy

volumes:
  robopool-data:
