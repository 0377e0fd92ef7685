# symray — multi-stage image: build on Debian 12 with the -dev packages using
# the same scripts as the README (scripts/deps.sh, scripts/build.sh), run on
# Debian 12 slim with only the runtime libraries, as a non-root user.
FROM debian:bookworm AS build
WORKDIR /src
COPY scripts/deps.sh scripts/deps.sh
RUN scripts/deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
RUN scripts/build.sh \
 && ctest --test-dir build -L unit --output-on-failure \
 && cmake --install build --prefix /opt/symray

FROM debian:bookworm-slim
RUN apt-get update \
 && apt-get install -y --no-install-recommends libjansson4 libpng16-16 libwebp7 libwebpmux3 libgomp1 libmicrohttpd12 xplanet \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --home-dir /nonexistent --shell /usr/sbin/nologin symray \
 && mkdir -p /data && chown 10001:10001 /data
COPY --from=build /opt/symray /opt/symray
USER 10001:10001
WORKDIR /tmp
VOLUME /data
EXPOSE 8080
# libgomp's idle threads spin by default; a render service should not. The
# daemon sizes its OpenMP teams from the CPUs it may use (affinity and the
# cgroup cpu.max quota), so a container limit is respected.
ENV OMP_WAIT_POLICY=PASSIVE
# No curl in the image: bash's /dev/tcp and grep (both Essential in Debian).
HEALTHCHECK --interval=30s --timeout=3s --start-period=10s --retries=3 \
  CMD ["bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /healthz HTTP/1.0\\r\\n\\r\\n' >&3 && grep -q ' 200 ' <&3"]
ENTRYPOINT ["/opt/symray/bin/symray"]
CMD ["serve", "--bind", "0.0.0.0", "--port", "8080", "--data-dir", "/data", "--web-dir", "/opt/symray/share/symray/web"]
