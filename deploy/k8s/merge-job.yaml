# Merges the parts written by shard-job.yaml into the files the unsharded
# command writes (/data/sweep) and its stdout (/data/sweep/stdout.json): the
# counterpart of deploy/slurm/merge.sbatch. Apply it once job/gearopt-shards
# has completed (Kubernetes has no dependency between Jobs):
#
#   kubectl wait --for=condition=complete --timeout=24h job/gearopt-shards
#   kubectl apply -f deploy/k8s/merge-job.yaml
#   kubectl wait --for=condition=complete --timeout=1h job/gearopt-merge
apiVersion: batch/v1
kind: Job
metadata:
  name: gearopt-merge
  labels:
    app.kubernetes.io/name: gearopt
spec:
  backoffLimit: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: gearopt
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: gearopt:0.1.0   # the image of shard-job.yaml; needs /bin/sh
          command: ["/bin/sh", "-c"]
          # Only the parts of this split (part-*-of-N.jsonl); gearopt merge
          # checks that they belong to one study and cover every item once.
          args:
            - |
              set -e
              mkdir -p /data/sweep
              exec gearopt merge /data/sweep.parts/part-*-of-"$GEAROPT_SHARD_COUNT".jsonl \
                --out /data/sweep --json --quiet > /data/sweep/stdout.json
          env:
            - name: GEAROPT_SHARD_COUNT
              value: "3"   # N: = spec.completions of shard-job.yaml
          resources:
            requests:
              cpu: "1"
              memory: 1Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: gearopt-data
