msp_layer(nn msp::autograd msp::io nlohmann_json::nlohmann_json ZLIB::ZLIB)
