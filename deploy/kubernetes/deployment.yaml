# The planning service as a Kubernetes Deployment. Apply the folder:
#   kubectl apply -k deploy/kubernetes/
# Replace the image with yours (built from the repository's Dockerfile). docs/deploy.md
# says why each number is what it is.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: sead-planner
  labels:
    app.kubernetes.io/name: sead-planner
spec:
  replicas: 2
  revisionHistoryLimit: 3
  selector:
    matchLabels:
      app.kubernetes.io/name: sead-planner
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: sead-planner
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "8081"
        prometheus.io/path: /metrics
    spec:
      # Above SEAD_DRAIN_S (5) + SEAD_REQUEST_TIMEOUT_S (10): a plan under way at
      # SIGTERM finishes before the kubelet would kill the container.
      terminationGracePeriodSeconds: 30
      automountServiceAccountToken: false
      enableServiceLinks: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: sead-planner
          image: sead-planner:latest
          imagePullPolicy: IfNotPresent
          args: ["serve"]
          env:
            # One planning thread per CPU the container is given (not per node core).
            - name: SEAD_WORKERS
              value: "2"
            # Probes and metrics on their own listener, so a flood of client
            # connections on 8080 can never make the kubelet restart the pod.
            - name: SEAD_HEALTH_ADDR
              value: 0.0.0.0:8081
            - name: SEAD_LOG_FORMAT
              value: json
            - name: SEAD_DRAIN_S
              value: "5"
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
            - name: health
              containerPort: 8081
              protocol: TCP
          startupProbe:
            httpGet: {path: /readyz, port: health}
            periodSeconds: 1
            failureThreshold: 30
          readinessProbe:
            httpGet: {path: /readyz, port: health}
            periodSeconds: 2
            timeoutSeconds: 1
            failureThreshold: 1
          livenessProbe:
            httpGet: {path: /healthz, port: health}
            periodSeconds: 10
            timeoutSeconds: 2
            failureThreshold: 3
          resources:
            requests:
              cpu: "2"
              memory: 512Mi
            limits:
              memory: 1Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            privileged: false
            capabilities:
              drop: ["ALL"]
