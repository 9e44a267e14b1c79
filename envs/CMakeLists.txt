# envs depends on nothing else of ours.
msp_layer(envs nlohmann_json::nlohmann_json)
