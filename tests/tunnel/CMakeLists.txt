tk_test(tunnel_test
  SOURCES test_tunnels.cpp tunnel_test.cpp slab_projection_test.cpp break_uncertainty_test.cpp
  DEPS tk_tunnel
  LABELS unit)
tk_heavy_tests(tunnel_test Centreline.UTurnTunnelSwitchesToTheGraphOrdering
  Centreline.CurvedCircularTunnelWithinTwoCentimetres Profiles.AdaptiveSpacingIsDenserOnTheBend)
