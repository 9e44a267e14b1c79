msp_layer(selfplay msp::nn msp::envs)
