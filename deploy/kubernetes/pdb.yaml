# A node drain keeps at least one planner answering.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: sead-planner
  labels:
    app.kubernetes.io/name: sead-planner
spec:
  minAvailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: sead-planner
