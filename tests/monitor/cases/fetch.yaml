contracts: [fetch.contracts.yaml]
properties:
  - name: base_still_while_grasping
    never: running(go_kitchen) && (running(grasp_right) || running(grasp_left))
  - name: no_grasp_before_found
    precedence:
      no: started(grasp_right) || started(grasp_left)
      before: found
  - name: grasp_ends_soon
    response:
      whenever: started(grasp_left)
      eventually: "!running(grasp_left)"
      within: 4
  - name: ends_within_16_ticks
    termination: {within: 16}
