# control-lightkey: percentage of self-play episodes in which Bob reached Alice's end state (solid, band = +-1 std over seeds) and in which he did so at tB = 0 (dashed), per 1/40 of the horizon.
# Written by `msp report`; data in selfplay_success.dat. Restyle, then run: gnuplot selfplay_success.gp
set encoding utf8
set key below maxrows 3 font ',9'
set grid
set style fill transparent solid 0.2 noborder
set yrange [0:100]
set xlabel 'target episodes'
set ylabel 'self-play episodes (%)'
set title 'control-lightkey: Bob''s self-play success (mean ± std over seeds)'
set terminal pngcairo size 960,600 noenhanced font 'Sans,11'
set output 'selfplay_success.png'
plot 'selfplay_success.dat' index 0 using 1:($2-$3):($2+$3) with filledcurves lc rgb '#d95f02' notitle, \
     '' index 0 using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '#d95f02' title 'selfplay-repeat: Bob succeeds', \
     '' index 0 using 1:4 with lines dt 2 lw 1.5 lc rgb '#d95f02' title 'selfplay-repeat: at tB = 0', \
     'selfplay_success.dat' index 1 using 1:($2-$3):($2+$3) with filledcurves lc rgb '#7570b3' notitle, \
     '' index 1 using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '#7570b3' title 'selfplay-reverse: Bob succeeds', \
     '' index 1 using 1:4 with lines dt 2 lw 1.5 lc rgb '#7570b3' title 'selfplay-reverse: at tB = 0', \
     'selfplay_success.dat' index 2 using 1:($2-$3):($2+$3) with filledcurves lc rgb '#a6761d' notitle, \
     '' index 2 using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '#a6761d' title 'selfplay-repeat-small: Bob succeeds', \
     '' index 2 using 1:4 with lines dt 2 lw 1.5 lc rgb '#a6761d' title 'selfplay-repeat-small: at tB = 0', \
     'selfplay_success.dat' index 3 using 1:($2-$3):($2+$3) with filledcurves lc rgb '#666666' notitle, \
     '' index 3 using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '#666666' title 'selfplay-reverse-small: Bob succeeds', \
     '' index 3 using 1:4 with lines dt 2 lw 1.5 lc rgb '#666666' title 'selfplay-reverse-small: at tB = 0'
set terminal svg size 960,600 noenhanced font 'Sans,11' background rgb 'white'
set output 'selfplay_success.svg'
replot
unset output
