# control-mountaincar: running mean (k = 1000) of the target reward against target episodes; line = mean over seeds, band = bootstrap 95% interval of the mean.
# Written by `msp report`; data in reward_episodes.dat. Restyle, then run: gnuplot reward_episodes.gp
set encoding utf8
set key below maxrows 3 font ',9'
set grid
set style fill transparent solid 0.2 noborder
set ylabel 'target reward (running mean)'
set xlabel 'target episodes'
set title 'control-mountaincar: target reward, running mean over 1000 episodes (mean over seeds, 95% band)'
set terminal pngcairo size 960,600 noenhanced font 'Sans,11'
set output 'reward_episodes.png'
plot 'reward_episodes.dat' index 0 using 1:4:5 with filledcurves lc rgb '#1b9e77' notitle, \
     '' index 0 using 1:2 with lines lw 2 lc rgb '#1b9e77' title 'no-selfplay (10 seeds)', \
     'reward_episodes.dat' index 1 using 1:4:5 with filledcurves lc rgb '#d95f02' notitle, \
     '' index 1 using 1:2 with lines lw 2 lc rgb '#d95f02' title 'selfplay-repeat (10 seeds)', \
     'reward_episodes.dat' index 2 using 1:4:5 with filledcurves lc rgb '#7570b3' notitle, \
     '' index 2 using 1:2 with lines lw 2 lc rgb '#7570b3' title 'selfplay-reverse (10 seeds)', \
     'reward_episodes.dat' index 3 using 1:4:5 with filledcurves lc rgb '#e7298a' notitle, \
     '' index 3 using 1:2 with lines lw 2 lc rgb '#e7298a' title 'memory-reverse (10 seeds)', \
     'reward_episodes.dat' index 4 using 1:4:5 with filledcurves lc rgb '#66a61e' notitle, \
     '' index 4 using 1:2 with lines lw 2 lc rgb '#66a61e' title 'selfplay-repeat-norm (10 seeds)', \
     'reward_episodes.dat' index 5 using 1:4:5 with filledcurves lc rgb '#e6ab02' notitle, \
     '' index 5 using 1:2 with lines lw 2 lc rgb '#e6ab02' title 'selfplay-reverse-norm (10 seeds)', \
     'reward_episodes.dat' index 6 using 1:4:5 with filledcurves lc rgb '#a6761d' notitle, \
     '' index 6 using 1:2 with lines lw 2 lc rgb '#a6761d' title 'selfplay-repeat-aftertest (10 seeds)', \
     'reward_episodes.dat' index 7 using 1:4:5 with filledcurves lc rgb '#666666' notitle, \
     '' index 7 using 1:2 with lines lw 2 lc rgb '#666666' title 'selfplay-reverse-aftertest (10 seeds)', \
     'reward_episodes.dat' index 8 using 1:4:5 with filledcurves lc rgb '#1b9e77' notitle, \
     '' index 8 using 1:2 with lines lw 2 lc rgb '#1b9e77' title 'selfplay-repeat-norm-c10x (10 seeds)', \
     'reward_episodes.dat' index 9 using 1:4:5 with filledcurves lc rgb '#d95f02' notitle, \
     '' index 9 using 1:2 with lines lw 2 lc rgb '#d95f02' title 'selfplay-repeat-norm-c100x (10 seeds)', \
     'reward_episodes.dat' index 10 using 1:4:5 with filledcurves lc rgb '#7570b3' notitle, \
     '' index 10 using 1:2 with lines lw 2 lc rgb '#7570b3' title 'selfplay-repeat-norm-tmax100 (10 seeds)', \
     'reward_episodes.dat' index 11 using 1:4:5 with filledcurves lc rgb '#e7298a' notitle, \
     '' index 11 using 1:2 with lines lw 2 lc rgb '#e7298a' title 'selfplay-repeat-norm-alternate (10 seeds)', \
     'reward_episodes.dat' index 12 using 1:4:5 with filledcurves lc rgb '#66a61e' notitle, \
     '' index 12 using 1:2 with lines lw 2 lc rgb '#66a61e' title 'selfplay-repeat-tight (10 seeds)', \
     'reward_episodes.dat' index 13 using 1:4:5 with filledcurves lc rgb '#e6ab02' notitle, \
     '' index 13 using 1:2 with lines lw 2 lc rgb '#e6ab02' title 'selfplay-reverse-tight (10 seeds)', \
     'reward_episodes.dat' index 14 using 1:4:5 with filledcurves lc rgb '#1b9e77' notitle, \
     '' index 14 using 1:2 with lines lw 2 lc rgb '#1b9e77' title 'memory-learned-reverse (10 seeds)'
set terminal svg size 960,600 noenhanced font 'Sans,11' background rgb 'white'
set output 'reward_episodes.svg'
replot
unset output
