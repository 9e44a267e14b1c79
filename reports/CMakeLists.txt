# Reports: statistics, the paper's tables, figures (gnuplot), report.md.
msp_layer(reports msp::experiments)
