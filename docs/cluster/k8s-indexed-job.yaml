# A study of 100000 trials split into 8 shards: a Kubernetes Indexed Job
# (one pod per completion index 0…7) writes shard files to a shared volume,
# then a merge Job joins them (see docs/cluster.md).
#
#   kubectl apply -f docs/cluster/k8s-indexed-job.yaml -l step=shards   # volume + shards
#   kubectl wait --for=condition=complete job/pnf-shards --timeout=24h
#   kubectl apply -f docs/cluster/k8s-indexed-job.yaml -l step=merge    # the merge
#
# pnf reads the shard index from JOB_COMPLETION_INDEX (set by Kubernetes in
# every pod of an Indexed Job); `--shard env/8` must match `completions`.
# The image is any image with the `pnf` binary and the scenario, e.g. built
# from this repository with `cargo install --path .`.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: pnf-study
  labels:
    step: shards
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 10Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: pnf-shards
  labels:
    step: shards
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: pnf:latest
          resources:
            requests:
              cpu: "2"
          command: ["/bin/sh", "-c"]
          args:
            - >-
              pnf trials /scenarios/paper-table1.toml --trials 100000 --seed 0
              --shard env/8 --jobs 2 --quiet --json
              > /study/shard-$(JOB_COMPLETION_INDEX).json.part
              && mv /study/shard-$(JOB_COMPLETION_INDEX).json.part
              /study/shard-$(JOB_COMPLETION_INDEX).json
          volumeMounts:
            - name: study
              mountPath: /study
      volumes:
        - name: study
          persistentVolumeClaim:
            claimName: pnf-study
---
# Apply after job/pnf-shards is complete. Exits 1 (and the Job fails) if a
# shard is missing or was interrupted.
apiVersion: batch/v1
kind: Job
metadata:
  name: pnf-merge
  labels:
    step: merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: pnf:latest
          command: ["/bin/sh", "-c"]
          args:
            - >-
              pnf trials merge /study/shard-*.json --json --csv /study/study.csv
              > /study/study.json
          volumeMounts:
            - name: study
              mountPath: /study
      volumes:
        - name: study
          persistentVolumeClaim:
            claimName: pnf-study
