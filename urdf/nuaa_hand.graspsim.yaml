# The NUAA hand described beside its URDF, as a published hand would be (urdf/README.md, "A hand
# description beside the URDF"). It says what the <graspsim> element inside nuaa_hand.urdf says,
# and runs the same trials (tests/sim/hand_sidecar_test.cc); a scene or a batch takes this file
# wherever it takes a URDF (hand.urdf: nuaa_hand.graspsim.yaml).
urdf: nuaa_hand.urdf
palm: palm
# the grasp frame G: where the thumb and finger pads meet (a link of the URDF, or a pose on one:
# {link: palm, xyz: [0, 0, 0.07], rpy_deg: [180, 0, 0]})
grasp_frame: grasp_frame
max_opening_m: 0.100
# each digit by its chain of links, base to tip
thumb: {name: thumb, base: thumb_metacarpal, tip: thumb_distal}
fingers:
  - {name: index, base: index_knuckle, tip: index_distal}
  - {name: middle, base: middle_knuckle, tip: middle_distal}
  - {name: ring, base: ring_knuckle, tip: ring_distal}
  - {name: little, base: little_knuckle, tip: little_distal}
# closing joints start at `open` and close toward their upper limit; held joints keep `position`;
# an anvil (the thumb) is position-held once it stalls
joints:
  - {close: index_mcp_flex, open: 0.9}
  - {close: index_pip_flex, open: 0.1}
  - {hold: index_abduction, position: 0}
  - {close: middle_mcp_flex, open: 0.9}
  - {close: middle_pip_flex, open: 0.1}
  - {hold: middle_abduction, position: 0}
  - {close: ring_mcp_flex, open: 0.9}
  - {close: ring_pip_flex, open: 0.1}
  - {hold: ring_abduction, position: 0}
  - {close: little_mcp_flex, open: 0.9}
  - {close: little_pip_flex, open: 0.1}
  - {hold: little_abduction, position: 0}
  - {hold: thumb_opposition, position: 0}
  - {close: thumb_mcp_flex, open: 0.9, anvil: true}
  - {close: thumb_ip_flex, open: 0.1, anvil: true}
# the fingertip pinch for narrow pairs: joint positions by tip separation
pinch:
  frame: pinch_frame
  max_width_m: 0.0350
  joints: [thumb_mcp_flex, thumb_ip_flex, index_mcp_flex, index_pip_flex, middle_mcp_flex, middle_pip_flex, ring_mcp_flex, ring_pip_flex, little_mcp_flex, little_pip_flex]
  poses:
    - {width_m: 0.010, q: [1.9873, 0.6806, 1.7211, 1.1195, 1.6558, 1.2228, 1.7003, 1.1422, 2.0000, 0.6853]}
    - {width_m: 0.015, q: [1.9210, 0.7788, 1.6679, 1.1646, 1.6071, 1.2622, 1.6474, 1.1863, 1.9515, 0.7264]}
    - {width_m: 0.020, q: [1.8582, 0.8668, 1.6152, 1.2071, 1.5586, 1.2996, 1.5951, 1.2279, 1.8673, 0.8089]}
    - {width_m: 0.025, q: [1.7978, 0.9468, 1.5631, 1.2472, 1.5101, 1.3352, 1.5432, 1.2673, 1.7899, 0.8802]}
    - {width_m: 0.030, q: [1.7392, 1.0200, 1.5112, 1.2851, 1.4616, 1.3690, 1.4914, 1.3045, 1.7171, 0.9433]}
    - {width_m: 0.035, q: [1.6819, 1.0875, 1.4594, 1.3208, 1.4129, 1.4012, 1.4397, 1.3398, 1.6474, 1.0002]}
    - {width_m: 0.040, q: [1.6254, 1.1499, 1.4076, 1.3546, 1.3639, 1.4317, 1.3880, 1.3730, 1.5801, 1.0518]}
    - {width_m: 0.045, q: [1.5696, 1.2075, 1.3557, 1.3863, 1.3146, 1.4605, 1.3362, 1.4043, 1.5145, 1.0989]}
    - {width_m: 0.050, q: [1.5143, 1.2609, 1.3037, 1.4162, 1.2650, 1.4877, 1.2841, 1.4337, 1.4502, 1.1420]}
    - {width_m: 0.055, q: [1.4592, 1.3101, 1.2514, 1.4440, 1.2149, 1.5131, 1.2318, 1.4612, 1.3870, 1.1815]}
    - {width_m: 0.060, q: [1.4043, 1.3554, 1.1988, 1.4699, 1.1643, 1.5369, 1.1791, 1.4868, 1.3247, 1.2176]}
