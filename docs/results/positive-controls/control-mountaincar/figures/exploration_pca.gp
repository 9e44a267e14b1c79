# control-mountaincar: Alice's (s0, sT) pairs projected by one joint 2-D PCA; a segment from start (dot) to end per pair.
# Written by `msp report`; data in exploration_pca.dat. Restyle, then run: gnuplot exploration_pca.gp
set encoding utf8
set key below
set grid
set size ratio -1
set xlabel 'PC1'
set ylabel 'PC2'
set title 'control-mountaincar: Alice''s start -> end states (joint PCA)'
set terminal pngcairo size 960,600 noenhanced font 'Sans,11'
set output 'exploration_pca.png'
plot 'exploration_pca.dat' index 0 using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#60d95f02' title 'selfplay-repeat (1000 of 20000 pairs)', \
     '' index 0 using 1:2 with points pt 7 ps 0.4 lc rgb '#60d95f02' notitle, \
     'exploration_pca.dat' index 1 using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#607570b3' title 'selfplay-reverse (1000 of 20000 pairs)', \
     '' index 1 using 1:2 with points pt 7 ps 0.4 lc rgb '#607570b3' notitle, \
     'exploration_pca.dat' index 2 using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#60e7298a' title 'memory-reverse (1000 of 20000 pairs)', \
     '' index 2 using 1:2 with points pt 7 ps 0.4 lc rgb '#60e7298a' notitle, \
     'exploration_pca.dat' index 3 using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#6066a61e' title 'selfplay-repeat-norm (1000 of 20000 pairs)', \
     '' index 3 using 1:2 with points pt 7 ps 0.4 lc rgb '#6066a61e' notitle, \
     'exploration_pca.dat' index 4 using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#60e6ab02' title 'selfplay-reverse-norm (1000 of 20000 pairs)', \
     '' index 4 using 1:2 with points pt 7 ps 0.4 lc rgb '#60e6ab02' notitle, \
     'exploration_pca.dat' index 5 using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#60a6761d' title 'selfplay-repeat-aftertest (1000 of 20000 pairs)', \
     '' index 5 using 1:2 with points pt 7 ps 0.4 lc rgb '#60a6761d' notitle, \
     'exploration_pca.dat' index 6 using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#60666666' title 'selfplay-reverse-aftertest (1000 of 20000 pairs)', \
     '' index 6 using 1:2 with points pt 7 ps 0.4 lc rgb '#60666666' notitle, \
     'exploration_pca.dat' index 7 using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#601b9e77' title 'selfplay-repeat-norm-c10x (1000 of 20000 pairs)', \
     '' index 7 using 1:2 with points pt 7 ps 0.4 lc rgb '#601b9e77' notitle, \
     'exploration_pca.dat' index 8 using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#60d95f02' title 'selfplay-repeat-norm-c100x (1000 of 20000 pairs)', \
     '' index 8 using 1:2 with points pt 7 ps 0.4 lc rgb '#60d95f02' notitle, \
     'exploration_pca.dat' index 9 using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#607570b3' title 'selfplay-repeat-norm-tmax100 (1000 of 20000 pairs)', \
     '' index 9 using 1:2 with points pt 7 ps 0.4 lc rgb '#607570b3' notitle, \
     'exploration_pca.dat' index 10 using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#60e7298a' title 'selfplay-repeat-norm-alternate (1000 of 20000 pairs)', \
     '' index 10 using 1:2 with points pt 7 ps 0.4 lc rgb '#60e7298a' notitle, \
     'exploration_pca.dat' index 11 using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#6066a61e' title 'selfplay-repeat-tight (1000 of 20000 pairs)', \
     '' index 11 using 1:2 with points pt 7 ps 0.4 lc rgb '#6066a61e' notitle, \
     'exploration_pca.dat' index 12 using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#60e6ab02' title 'selfplay-reverse-tight (1000 of 20000 pairs)', \
     '' index 12 using 1:2 with points pt 7 ps 0.4 lc rgb '#60e6ab02' notitle, \
     'exploration_pca.dat' index 13 using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#601b9e77' title 'memory-learned-reverse (1000 of 20000 pairs)', \
     '' index 13 using 1:2 with points pt 7 ps 0.4 lc rgb '#601b9e77' notitle
set terminal svg size 960,600 noenhanced font 'Sans,11' background rgb 'white'
set output 'exploration_pca.svg'
replot
unset output
