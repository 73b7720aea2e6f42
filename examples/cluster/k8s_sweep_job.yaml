# A sweep as a Kubernetes Indexed Job: pod i runs shard (i+1)/N into a shared volume; the merge
# Job runs after it (kubectl wait --for=condition=complete job/surge-sweep; then apply the merge).
#
#   kubectl apply -f examples/cluster/k8s_sweep_job.yaml
apiVersion: batch/v1
kind: Job
metadata:
  name: surge-sweep
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: surge:0.1.0   # an image with the surge binary and the sweep files
          command: ["sh", "-c"]
          args:
            - >-
              surge sweep /work/examples/scenarios/sweep_w4_10000.toml
              --shard $((JOB_COMPLETION_INDEX + 1))/8 --threads 2
              --csv /results/part-$((JOB_COMPLETION_INDEX + 1)).csv
          resources:
            requests: {cpu: "2", memory: "512Mi"}
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: surge-results}
---
apiVersion: batch/v1
kind: Job
metadata:
  name: surge-merge
spec:
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: surge:0.1.0
          command: ["sh", "-c", "surge sweep merge /results/sweep.csv --cases 10000 /results/part-*.csv"]
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: surge-results}
