- op: add
  path: /spec/template/spec/containers/0/args/-
  value: --device=cuda:0
- op: add
  path: /spec/template/spec/containers/0/resources/limits/nvidia.com~1gpu
  value: 1
- op: add
  path: /spec/template/spec/containers/0/resources/requests/nvidia.com~1gpu
  value: 1
- op: replace
  path: /spec/template/spec/containers/0/command
  value: ["/opt/actioncache/build/server/policy_server"]
