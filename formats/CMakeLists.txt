# The file formats: scenario files (YAML, composed from base files and --set overrides), the
# learner section, policy files, checkpoints and result files.
wcs_library(formats
  SOURCES yaml_reader.cc sweep_file.cc scenario_file.cc scenario_compose.cc scenario_parse.cc scenario_write.cc learner_section.cc policy_file.cc checkpoint.cc output.cc results.cc dp_table.cc
  PUBLIC wcs::rl yaml-cpp
  PRIVATE nlohmann_json::nlohmann_json)
