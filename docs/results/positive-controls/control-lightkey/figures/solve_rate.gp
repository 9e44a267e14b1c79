# control-lightkey: fraction of each setting's seeds whose mean target reward over 1000 consecutive target episodes has reached -4.500, against target episodes.
# Written by `msp report`; data in solve_rate.dat. Restyle, then run: gnuplot solve_rate.gp
set encoding utf8
set key below maxrows 3 font ',9'
set grid
set yrange [-0.02:1.02]
set xlabel 'target episodes'
set ylabel 'fraction of seeds solved'
set title 'control-lightkey: solve rate'
set terminal pngcairo size 960,600 noenhanced font 'Sans,11'
set output 'solve_rate.png'
plot 'solve_rate.dat' index 0 using 1:2 with steps lw 2 lc rgb '#1b9e77' title 'no-selfplay (10 seeds)', \
     'solve_rate.dat' index 1 using 1:2 with steps lw 2 lc rgb '#d95f02' title 'selfplay-repeat (10 seeds)', \
     'solve_rate.dat' index 2 using 1:2 with steps lw 2 lc rgb '#7570b3' title 'selfplay-reverse (10 seeds)'
set terminal svg size 960,600 noenhanced font 'Sans,11' background rgb 'white'
set output 'solve_rate.svg'
replot
unset output
