# Image for cluster/rayjob.yaml: Ray plus this package. Build from the repository root:
#   docker build -f cluster/Dockerfile -t REGISTRY/oceanloc:2.60.1 .
FROM rayproject/ray:2.60.1-py311-cpu
COPY --chown=ray:users pyproject.toml README.md /home/ray/oceanloc/
COPY --chown=ray:users datagen /home/ray/oceanloc/datagen
COPY --chown=ray:users configs /home/ray/oceanloc/configs
RUN pip install --no-cache-dir -e /home/ray/oceanloc
