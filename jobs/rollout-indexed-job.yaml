# Kubernetes Indexed Job: one shard of a `twip rollout` batch per completion
# index (docs/rollout.md). completions = parallelism = the shard count, and
# SHARDS below must equal it. Results go to a ReadWriteMany volume, one
# directory per shard; a pod that is evicted or fails is restarted on the same
# index and resumes from its directory. Afterwards:
#   build/twip rollout merge /results/mc1000/shard_* --out /results/mc1000/merged
# (for example from a pod that mounts the same claim).
#
#   kubectl create configmap twip-scenario --from-file=scenario.json=scenarios/setpoint_0p3m.json
#   kubectl apply -f jobs/rollout-indexed-job.yaml
apiVersion: batch/v1
kind: Job
metadata:
  name: twip-rollout
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimit: 64
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: rollout
          # The project built at /opt/twip-twin with build/twip and its .venv
          # (the Parquet table): jobs/Dockerfile; replace with your registry's name.
          image: registry.example.org/twip-twin:latest
          workingDir: /opt/twip-twin
          env:
            - name: COUNT
              value: "1000"
            - name: SHARDS
              value: "16"
            - name: THREADS
              value: "4"
            - name: OUT
              value: /results/mc1000
          command: ["/bin/sh", "-c"]
          args:
            - >-
              mkdir -p "$OUT" &&
              exec build/twip rollout --scenario /config/scenario.json --count "$COUNT"
              --threads "$THREADS" --shard "$JOB_COMPLETION_INDEX/$SHARDS"
              --out "$OUT/shard_$JOB_COMPLETION_INDEX"
          resources:
            requests:
              cpu: "4"
              memory: 1Gi
            limits:
              memory: 2Gi
          volumeMounts:
            - name: results
              mountPath: /results
            - name: scenario
              mountPath: /config
              readOnly: true
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: twip-results
        - name: scenario
          configMap:
            name: twip-scenario
