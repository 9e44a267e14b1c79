# control-mountaincar: fraction of each setting's seeds whose mean target reward over 100 consecutive target episodes has reached 0.500, against target episodes.
# Written by `msp report`; data in solve_rate.dat. Restyle, then run: gnuplot solve_rate.gp
set encoding utf8
set key below maxrows 3 font ',9'
set grid
set yrange [-0.02:1.02]
set xlabel 'target episodes'
set ylabel 'fraction of seeds solved'
set title 'control-mountaincar: solve rate'
set terminal pngcairo size 960,600 noenhanced font 'Sans,11'
set output 'solve_rate.png'
plot 'solve_rate.dat' index 0 using 1:2 with steps lw 2 lc rgb '#1b9e77' title 'no-selfplay (10 seeds)', \
     'solve_rate.dat' index 1 using 1:2 with steps lw 2 lc rgb '#d95f02' title 'selfplay-repeat (10 seeds)', \
     'solve_rate.dat' index 2 using 1:2 with steps lw 2 lc rgb '#7570b3' title 'selfplay-reverse (10 seeds)', \
     'solve_rate.dat' index 3 using 1:2 with steps lw 2 lc rgb '#e7298a' title 'memory-reverse (10 seeds)', \
     'solve_rate.dat' index 4 using 1:2 with steps lw 2 lc rgb '#66a61e' title 'selfplay-repeat-norm (10 seeds)', \
     'solve_rate.dat' index 5 using 1:2 with steps lw 2 lc rgb '#e6ab02' title 'selfplay-reverse-norm (10 seeds)', \
     'solve_rate.dat' index 6 using 1:2 with steps lw 2 lc rgb '#a6761d' title 'selfplay-repeat-aftertest (10 seeds)', \
     'solve_rate.dat' index 7 using 1:2 with steps lw 2 lc rgb '#666666' title 'selfplay-reverse-aftertest (10 seeds)', \
     'solve_rate.dat' index 8 using 1:2 with steps lw 2 lc rgb '#1b9e77' title 'selfplay-repeat-norm-c10x (10 seeds)', \
     'solve_rate.dat' index 9 using 1:2 with steps lw 2 lc rgb '#d95f02' title 'selfplay-repeat-norm-c100x (10 seeds)', \
     'solve_rate.dat' index 10 using 1:2 with steps lw 2 lc rgb '#7570b3' title 'selfplay-repeat-norm-tmax100 (10 seeds)', \
     'solve_rate.dat' index 11 using 1:2 with steps lw 2 lc rgb '#e7298a' title 'selfplay-repeat-norm-alternate (10 seeds)', \
     'solve_rate.dat' index 12 using 1:2 with steps lw 2 lc rgb '#66a61e' title 'selfplay-repeat-tight (10 seeds)', \
     'solve_rate.dat' index 13 using 1:2 with steps lw 2 lc rgb '#e6ab02' title 'selfplay-reverse-tight (10 seeds)', \
     'solve_rate.dat' index 14 using 1:2 with steps lw 2 lc rgb '#1b9e77' title 'memory-learned-reverse (10 seeds)'
set terminal svg size 960,600 noenhanced font 'Sans,11' background rgb 'white'
set output 'solve_rate.svg'
replot
unset output
