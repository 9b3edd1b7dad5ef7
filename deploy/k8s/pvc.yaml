# Shared volume of a sharded gearopt study: the parts of every shard pod and
# the merged output. ReadWriteMany, since the shard pods may run on several
# nodes at once (NFS, CephFS, EFS, Filestore, ...); set storageClassName to
# such a class of your cluster.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: gearopt-data
  labels:
    app.kubernetes.io/name: gearopt
spec:
  accessModes: ["ReadWriteMany"]
  # storageClassName: nfs-client
  resources:
    requests:
      storage: 10Gi
