tk_test(tunnel_test
  SOURCES test_tunnels.cpp tunnel_test.cpp
  DEPS tk_tunnel
  LABELS unit)
