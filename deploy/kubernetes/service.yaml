# Clients reach the planner on port 80; probes and metrics stay on the pods' own port.
apiVersion: v1
kind: Service
metadata:
  name: sead-planner
  labels:
    app.kubernetes.io/name: sead-planner
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: sead-planner
  ports:
    - name: http
      port: 80
      targetPort: http
      protocol: TCP
