# control-mountaincar: percentage of self-play episodes in which Bob reached Alice's end state (solid, band = bootstrap 95% interval of the mean over seeds) and in which he did so at tB = 0 (dashed), per 1/40 of the horizon.
# Written by `msp report`; data in selfplay_success.dat. Restyle, then run: gnuplot selfplay_success.gp
set encoding utf8
set key below maxrows 3 font ',9'
set grid
set style fill transparent solid 0.2 noborder
set yrange [0:100]
set xlabel 'target episodes'
set ylabel 'self-play episodes (%)'
set title 'control-mountaincar: Bob''s self-play success (mean over seeds, 95% bootstrap band)'
set terminal pngcairo size 960,600 noenhanced font 'Sans,11'
set output 'selfplay_success.png'
plot 'selfplay_success.dat' index 0 using 1:4:5 with filledcurves lc rgb '#d95f02' notitle, \
     '' index 0 using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '#d95f02' title 'selfplay-repeat: Bob succeeds', \
     '' index 0 using 1:6 with lines dt 2 lw 1.5 lc rgb '#d95f02' title 'selfplay-repeat: at tB = 0', \
     'selfplay_success.dat' index 1 using 1:4:5 with filledcurves lc rgb '#7570b3' notitle, \
     '' index 1 using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '#7570b3' title 'selfplay-reverse: Bob succeeds', \
     '' index 1 using 1:6 with lines dt 2 lw 1.5 lc rgb '#7570b3' title 'selfplay-reverse: at tB = 0', \
     'selfplay_success.dat' index 2 using 1:4:5 with filledcurves lc rgb '#e7298a' notitle, \
     '' index 2 using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '#e7298a' title 'memory-reverse: Bob succeeds', \
     '' index 2 using 1:6 with lines dt 2 lw 1.5 lc rgb '#e7298a' title 'memory-reverse: at tB = 0', \
     'selfplay_success.dat' index 3 using 1:4:5 with filledcurves lc rgb '#66a61e' notitle, \
     '' index 3 using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '#66a61e' title 'selfplay-repeat-norm: Bob succeeds', \
     '' index 3 using 1:6 with lines dt 2 lw 1.5 lc rgb '#66a61e' title 'selfplay-repeat-norm: at tB = 0', \
     'selfplay_success.dat' index 4 using 1:4:5 with filledcurves lc rgb '#e6ab02' notitle, \
     '' index 4 using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '#e6ab02' title 'selfplay-reverse-norm: Bob succeeds', \
     '' index 4 using 1:6 with lines dt 2 lw 1.5 lc rgb '#e6ab02' title 'selfplay-reverse-norm: at tB = 0', \
     'selfplay_success.dat' index 5 using 1:4:5 with filledcurves lc rgb '#a6761d' notitle, \
     '' index 5 using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '#a6761d' title 'selfplay-repeat-aftertest: Bob succeeds', \
     '' index 5 using 1:6 with lines dt 2 lw 1.5 lc rgb '#a6761d' title 'selfplay-repeat-aftertest: at tB = 0', \
     'selfplay_success.dat' index 6 using 1:4:5 with filledcurves lc rgb '#666666' notitle, \
     '' index 6 using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '#666666' title 'selfplay-reverse-aftertest: Bob succeeds', \
     '' index 6 using 1:6 with lines dt 2 lw 1.5 lc rgb '#666666' title 'selfplay-reverse-aftertest: at tB = 0', \
     'selfplay_success.dat' index 7 using 1:4:5 with filledcurves lc rgb '#1b9e77' notitle, \
     '' index 7 using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '#1b9e77' title 'selfplay-repeat-norm-c10x: Bob succeeds', \
     '' index 7 using 1:6 with lines dt 2 lw 1.5 lc rgb '#1b9e77' title 'selfplay-repeat-norm-c10x: at tB = 0', \
     'selfplay_success.dat' index 8 using 1:4:5 with filledcurves lc rgb '#d95f02' notitle, \
     '' index 8 using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '#d95f02' title 'selfplay-repeat-norm-c100x: Bob succeeds', \
     '' index 8 using 1:6 with lines dt 2 lw 1.5 lc rgb '#d95f02' title 'selfplay-repeat-norm-c100x: at tB = 0', \
     'selfplay_success.dat' index 9 using 1:4:5 with filledcurves lc rgb '#7570b3' notitle, \
     '' index 9 using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '#7570b3' title 'selfplay-repeat-norm-tmax100: Bob succeeds', \
     '' index 9 using 1:6 with lines dt 2 lw 1.5 lc rgb '#7570b3' title 'selfplay-repeat-norm-tmax100: at tB = 0', \
     'selfplay_success.dat' index 10 using 1:4:5 with filledcurves lc rgb '#e7298a' notitle, \
     '' index 10 using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '#e7298a' title 'selfplay-repeat-norm-alternate: Bob succeeds', \
     '' index 10 using 1:6 with lines dt 2 lw 1.5 lc rgb '#e7298a' title 'selfplay-repeat-norm-alternate: at tB = 0', \
     'selfplay_success.dat' index 11 using 1:4:5 with filledcurves lc rgb '#66a61e' notitle, \
     '' index 11 using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '#66a61e' title 'selfplay-repeat-tight: Bob succeeds', \
     '' index 11 using 1:6 with lines dt 2 lw 1.5 lc rgb '#66a61e' title 'selfplay-repeat-tight: at tB = 0', \
     'selfplay_success.dat' index 12 using 1:4:5 with filledcurves lc rgb '#e6ab02' notitle, \
     '' index 12 using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '#e6ab02' title 'selfplay-reverse-tight: Bob succeeds', \
     '' index 12 using 1:6 with lines dt 2 lw 1.5 lc rgb '#e6ab02' title 'selfplay-reverse-tight: at tB = 0', \
     'selfplay_success.dat' index 13 using 1:4:5 with filledcurves lc rgb '#1b9e77' notitle, \
     '' index 13 using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '#1b9e77' title 'memory-learned-reverse: Bob succeeds', \
     '' index 13 using 1:6 with lines dt 2 lw 1.5 lc rgb '#1b9e77' title 'memory-learned-reverse: at tB = 0'
set terminal svg size 960,600 noenhanced font 'Sans,11' background rgb 'white'
set output 'selfplay_success.svg'
replot
unset output
