# The image the Kubernetes Indexed Job (jobs/rollout-indexed-job.yaml) runs:
# twip-twin built at /opt/twip-twin with its .venv, by the project's own
# scripts, on the Debian 12 the project targets. Build from the repository root:
#   docker build -f jobs/Dockerfile -t <registry>/twip-twin:<tag> .
# then set that name as the manifest's `image`.
FROM debian:12
COPY . /opt/twip-twin
WORKDIR /opt/twip-twin
RUN rm -rf build .venv out \
 && scripts/bootstrap.sh \
 && scripts/build.sh \
 && rm -rf /var/lib/apt/lists/*
