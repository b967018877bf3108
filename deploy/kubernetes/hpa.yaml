# More replicas when the planners' CPU is busy. Planning is CPU-bound and every plan
# runs on the pod's SEAD_WORKERS threads, so CPU use is the load signal.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: sead-planner
  labels:
    app.kubernetes.io/name: sead-planner
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: sead-planner
  minReplicas: 2
  maxReplicas: 10
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleDown:
      stabilizationWindowSeconds: 300
