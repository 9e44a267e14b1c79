# Experiments: configuration files, names, run folders and their protocol,
# the run log's writer and reader, planning, the local and Slurm backends,
# progress. Needs toml++ and fmt (the command line's dependencies).
msp_layer(experiments msp::selfplay msp::io tomlplusplus::tomlplusplus fmt::fmt nlohmann_json::nlohmann_json)
