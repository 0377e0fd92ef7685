# deploy/compose.yaml — two symray replicas built from the Dockerfile behind
# Debian's nginx with deploy/nginx.conf (least_conn, a shared proxy_cache,
# failover on 503). `docker compose -f deploy/compose.yaml up --build`, then
# http://localhost:8080/. Host networking (Linux) lets deploy/nginx.conf run
# unchanged: the replicas listen on 127.0.0.1:8081 and :8082, nginx on :8080,
# exactly as on one machine (tests/nginx/nginx_test.sh tests that file).
name: symray

x-replica: &replica
  build:
    context: ..
    dockerfile: Dockerfile
  image: symray:latest
  network_mode: host
  restart: unless-stopped
  stop_signal: SIGTERM
  stop_grace_period: 75s        # longer than --deadline (60 s): in-flight renders drain
  cpus: 2                       # the daemon sizes OpenMP from the cgroup quota
  environment:
    OMP_WAIT_POLICY: PASSIVE

services:
  symray1:
    <<: *replica
    command: ["serve", "--bind", "127.0.0.1", "--port", "8081", "--trusted-proxy", "127.0.0.1/32",
              "--data-dir", "/data", "--web-dir", "/opt/symray/share/symray/web"]
    volumes: ["skies1:/data"]
    healthcheck:
      test: ["CMD", "bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8081 && printf 'GET /readyz HTTP/1.0\\r\\n\\r\\n' >&3 && grep -q ' 200 ' <&3"]
      interval: 10s
      timeout: 3s
      retries: 3

  symray2:
    <<: *replica
    command: ["serve", "--bind", "127.0.0.1", "--port", "8082", "--trusted-proxy", "127.0.0.1/32",
              "--data-dir", "/data", "--web-dir", "/opt/symray/share/symray/web"]
    volumes: ["skies2:/data"]
    healthcheck:
      test: ["CMD", "bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8082 && printf 'GET /readyz HTTP/1.0\\r\\n\\r\\n' >&3 && grep -q ' 200 ' <&3"]
      interval: 10s
      timeout: 3s
      retries: 3

  nginx:
    image: debian:bookworm-slim
    network_mode: host
    restart: unless-stopped
    # Debian's nginx, as tested; the cache lives in a volume shared by nothing
    # else (one nginx: one cache for both replicas).
    command: ["bash", "-c", "apt-get update -qq && apt-get install -y -qq --no-install-recommends nginx >/dev/null && mkdir -p /var/cache/nginx && exec nginx -g 'daemon off;'"]
    volumes:
      - ./nginx.conf:/etc/nginx/nginx.conf:ro
      - nginx-cache:/var/cache/nginx
    depends_on:
      symray1: {condition: service_healthy}
      symray2: {condition: service_healthy}

volumes:
  skies1:
  skies2:
  nginx-cache:
