# One shard of a gearopt study per pod: an Indexed Job, the Kubernetes
# counterpart of deploy/slurm/shard.sbatch. Pod K (Kubernetes sets
# JOB_COMPLETION_INDEX=K) runs `gearopt ARGS... --shard auto` and writes
# /data/sweep.parts/part-K-of-N.jsonl on the shared volume (pvc.yaml).
# When every index has completed, run merge-job.yaml (docs/cluster.md):
#
#   kubectl apply -f deploy/k8s/pvc.yaml -f deploy/k8s/shard-job.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/gearopt-shards
#   kubectl apply -f deploy/k8s/merge-job.yaml
#
# To change the number of shards N, change `completions` and
# GEAROPT_SHARD_COUNT here and in merge-job.yaml together.
apiVersion: batch/v1
kind: Job
metadata:
  name: gearopt-shards
  labels:
    app.kubernetes.io/name: gearopt
spec:
  completionMode: Indexed
  completions: 3          # N, the number of shards: = GEAROPT_SHARD_COUNT below
  parallelism: 3          # pods running at once (up to N)
  backoffLimit: 6         # pod failures of the whole Job before it fails
  template:
    metadata:
      labels:
        app.kubernetes.io/name: gearopt
    spec:
      # A failed container restarts in its pod, and a pod that is evicted or
      # pre-empted is replaced with the same index: either way --resume
      # continues the part on the volume instead of starting over.
      restartPolicy: OnFailure
      containers:
        - name: shard
          # Any image with gearopt on PATH (e.g. debian:bookworm-slim plus
          # target/release/gearopt in /usr/local/bin).
          image: gearopt:0.1.0
          command: ["gearopt"]
          args:
            - sweep
            - --omega1
            - "0.5:1.0:0.02"
            - --phi2
            - "0:0.5:0.1"
            - --direction
            - both
            - --shard
            - auto
            - --resume
            - --out
            - /data/sweep.parts
          env:
            - name: GEAROPT_SHARD_COUNT
              value: "3"   # N: must equal spec.completions
            # gearopt's thread pool: the pod's CPUs, not the node's.
            - name: RAYON_NUM_THREADS
              valueFrom:
                resourceFieldRef:
                  resource: limits.cpu
                  divisor: "1"
          resources:
            requests:
              cpu: "2"
              memory: 1Gi
            limits:
              cpu: "2"
              memory: 2Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: gearopt-data
