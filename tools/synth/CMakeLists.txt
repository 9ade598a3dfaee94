# Scene command files are added here as the scenes land.
tk_tool(synth
  SOURCES
    chessboard_command.cpp
    face_command.cpp
    roadway_command.cpp
    tunnel_command.cpp
  DEPS tk_synth nlohmann_json::nlohmann_json)
