# control-lightkey: running mean (k = 10000) of the target reward against target episodes; line = mean over seeds, band = bootstrap 95% interval of the mean.
# Written by `msp report`; data in reward_episodes.dat. Restyle, then run: gnuplot reward_episodes.gp
set encoding utf8
set key below maxrows 3 font ',9'
set grid
set style fill transparent solid 0.2 noborder
set ylabel 'target reward (running mean)'
set xlabel 'target episodes'
set title 'control-lightkey: target reward, running mean over 10000 episodes (mean over seeds, 95% band)'
set terminal pngcairo size 960,600 noenhanced font 'Sans,11'
set output 'reward_episodes.png'
plot 'reward_episodes.dat' index 0 using 1:4:5 with filledcurves lc rgb '#1b9e77' notitle, \
     '' index 0 using 1:2 with lines lw 2 lc rgb '#1b9e77' title 'no-selfplay (10 seeds)', \
     'reward_episodes.dat' index 1 using 1:4:5 with filledcurves lc rgb '#d95f02' notitle, \
     '' index 1 using 1:2 with lines lw 2 lc rgb '#d95f02' title 'selfplay-repeat (10 seeds)', \
     'reward_episodes.dat' index 2 using 1:4:5 with filledcurves lc rgb '#7570b3' notitle, \
     '' index 2 using 1:2 with lines lw 2 lc rgb '#7570b3' title 'selfplay-reverse (10 seeds)'
set terminal svg size 960,600 noenhanced font 'Sans,11' background rgb 'white'
set output 'reward_episodes.svg'
replot
unset output
