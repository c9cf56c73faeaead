# tandemd on Debian 12: the same steps as CI (scripts/setup.sh, scripts/build.sh), then the daemon.
# Build from the repository root:  docker build -f docker/Dockerfile -t tandem .
FROM debian:12
WORKDIR /opt/tandem
COPY . /opt/tandem
RUN bash scripts/setup.sh && bash scripts/build.sh && rm -rf /var/lib/apt/lists/*
ENV PATH="/opt/tandem/build/bin:${PATH}" \
    TANDEM_DOMAIN=0
VOLUME /data
# The default DDS profile uses shared memory and UDP on 127.0.0.1 only: clients share the daemon's network and IPC
# namespaces (see compose.yaml).
ENTRYPOINT ["tandemd", "--data-dir", "/data"]
