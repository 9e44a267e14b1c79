# control-lightkey: Alice's (s0, sT) pairs projected by one joint 2-D PCA; a segment from start (dot) to end per pair.
# Written by `msp report`; data in exploration_pca.dat. Restyle, then run: gnuplot exploration_pca.gp
set encoding utf8
set key below
set grid
set size ratio -1
set xlabel 'PC1'
set ylabel 'PC2'
set title 'control-lightkey: Alice''s start -> end states (joint PCA)'
set terminal pngcairo size 960,600 noenhanced font 'Sans,11'
set output 'exploration_pca.png'
plot 'exploration_pca.dat' index 0 using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#60d95f02' title 'selfplay-repeat (1000 of 20000 pairs)', \
     '' index 0 using 1:2 with points pt 7 ps 0.4 lc rgb '#60d95f02' notitle, \
     'exploration_pca.dat' index 1 using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#607570b3' title 'selfplay-reverse (1000 of 20000 pairs)', \
     '' index 1 using 1:2 with points pt 7 ps 0.4 lc rgb '#607570b3' notitle, \
     'exploration_pca.dat' index 2 using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#60a6761d' title 'selfplay-repeat-small (1000 of 20000 pairs)', \
     '' index 2 using 1:2 with points pt 7 ps 0.4 lc rgb '#60a6761d' notitle, \
     'exploration_pca.dat' index 3 using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#60666666' title 'selfplay-reverse-small (1000 of 20000 pairs)', \
     '' index 3 using 1:2 with points pt 7 ps 0.4 lc rgb '#60666666' notitle
set terminal svg size 960,600 noenhanced font 'Sans,11' background rgb 'white'
set output 'exploration_pca.svg'
replot
unset output
