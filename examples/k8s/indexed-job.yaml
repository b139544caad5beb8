# A Kubernetes Indexed Job: 8 pods, each mapping its share of the objects on one volume
# (graspmap batch --shard auto reads JOB_COMPLETION_INDEX; --shards is the completions).
# Pods write /data/maps/<stem>/ and /data/maps/batch.K-of-8.json; a retried or rerun pod
# skips the objects it finished.
#
#   kubectl apply -f examples/k8s/indexed-job.yaml
#
# The image is any with the graspmap binary on its PATH (cargo install --path . in a
# Dockerfile); the volume claim holds /data/objects (clouds, or a manifest objects.csv).
apiVersion: batch/v1
kind: Job
metadata:
  name: graspmap-batch
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: graspmap
          image: graspmap:latest
          command:
            - graspmap
            - batch
            - /data/objects
            - --out
            - /data/maps
            - --shard
            - auto
            - --shards
            - "8"
            - --format
            - parquet
            - --quiet
          resources:
            requests:
              cpu: "4"
              memory: 4Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: graspmap-data
