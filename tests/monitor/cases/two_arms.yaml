contracts: [fetch.contracts.yaml]
properties:
  - name: one_grasp_at_a_time
    never: running(grasp_a) && running(grasp_b)
  - name: resource_exclusion
    resource_exclusion: true
