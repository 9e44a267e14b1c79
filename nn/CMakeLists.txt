msp_layer(nn msp::autograd nlohmann_json::nlohmann_json ZLIB::ZLIB)
