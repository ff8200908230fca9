# kubectl apply -k deploy/k8s   (after creating the Secret "robopool-secrets": docs/service.md)
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - raycluster.yaml
  - api.yaml
  - bridge.yaml
