# precision.gp — written by `symray bench precision`; run in this directory: gnuplot precision.gp
set terminal pngcairo size 1500,950 font 'DejaVu Sans,11'
set datafile missing 'NaN'
set logscale xy
set format x '10^{%L}'
set format y '10^{%L}'
set grid xtics ytics mxtics
set xlabel 'max angular error of the sky point against exact (rad)'
set ylabel 'CPU time per ray (µs, thread CPU time, median of repeats)'
set key outside right top vertical spacing 1.05 font ',10'
set xrange [1e-14:1]
set output 'precision_all.png'
set label 1 'goal 1e-4 rad, 20 µs' at 1e-4,20 point pt 3 ps 2.5 lc rgb '#e377c2' offset 1,-0.8
set label 2 'goal 1e-8 rad, 90 µs' at 1e-8,90 point pt 3 ps 2.5 lc rgb '#e377c2' offset 1,-0.8
set title "Work-precision, all rays (planar 220, global 232 with the pole rays): 20 of 28 families; points with a wrong or lost fate are left out\nAMD EPYC, 2 cores, 1 thread"
plot 'precision_plot.dat' index 0 using 2:3 with linespoints dt 2 pt 6 ps 0.8 lw 2 lc rgb '#bcbd22' title 'kahanli8-grouped planar fixed', \
     'precision_plot.dat' index 1 using 2:3 with linespoints dt 1 pt 7 ps 0.8 lw 2 lc rgb '#bcbd22' title 'kahanli8-grouped planar hybrid', \
     'precision_plot.dat' index 2 using 2:3 with linespoints dt 2 pt 6 ps 0.8 lw 2 lc rgb '#1f77b4' title 'yoshida6-grouped planar fixed', \
     'precision_plot.dat' index 3 using 2:3 with linespoints dt 1 pt 7 ps 0.8 lw 2 lc rgb '#1f77b4' title 'yoshida6-grouped planar hybrid', \
     'precision_plot.dat' index 4 using 2:3 with linespoints dt 2 pt 6 ps 0.8 lw 2 lc rgb '#ff7f0e' title 'yoshida4-grouped planar fixed', \
     'precision_plot.dat' index 5 using 2:3 with linespoints dt 1 pt 7 ps 0.8 lw 2 lc rgb '#ff7f0e' title 'yoshida4-grouped planar hybrid', \
     'precision_plot.dat' index 6 using 2:3 with linespoints dt 2 pt 6 ps 0.8 lw 2 lc rgb '#2ca02c' title 'suzuki5-grouped planar fixed', \
     'precision_plot.dat' index 7 using 2:3 with linespoints dt 1 pt 7 ps 0.8 lw 2 lc rgb '#2ca02c' title 'suzuki5-grouped planar hybrid', \
     'precision_plot.dat' index 8 using 2:3 with linespoints dt 2 pt 6 ps 0.8 lw 2 lc rgb '#e377c2' title 'kahanli6-grouped planar fixed', \
     'precision_plot.dat' index 9 using 2:3 with linespoints dt 1 pt 7 ps 0.8 lw 2 lc rgb '#e377c2' title 'kahanli6-grouped planar hybrid', \
     'precision_plot.dat' index 10 using 2:3 with linespoints dt 2 pt 6 ps 0.8 lw 2 lc rgb '#8c564b' title 's2 planar fixed', \
     'precision_plot.dat' index 11 using 2:3 with linespoints dt 1 pt 7 ps 0.8 lw 2 lc rgb '#8c564b' title 's2 planar hybrid', \
     'precision_plot.dat' index 14 using 2:3 with linespoints dt 2 pt 6 ps 0.8 lw 2 lc rgb '#9467bd' title 's4 planar fixed', \
     'precision_plot.dat' index 15 using 2:3 with linespoints dt 1 pt 7 ps 0.8 lw 2 lc rgb '#9467bd' title 's4 planar hybrid', \
     'precision_plot.dat' index 18 using 2:3 with linespoints dt 2 pt 6 ps 0.8 lw 2 lc rgb '#d62728' title 'rk4 planar fixed', \
     'precision_plot.dat' index 19 using 2:3 with linespoints dt 1 pt 7 ps 0.8 lw 2 lc rgb '#d62728' title 'rk4 planar hybrid', \
     'precision_plot.dat' index 22 using 2:3 with linespoints dt 2 pt 6 ps 0.8 lw 2 lc rgb '#17becf' title 'gl4 planar fixed', \
     'precision_plot.dat' index 23 using 2:3 with linespoints dt 1 pt 7 ps 0.8 lw 2 lc rgb '#17becf' title 'gl4 planar hybrid', \
     'precision_plot.dat' index 26 using 2:3 with linespoints dt 1 pt 5 ps 0.8 lw 2 lc rgb '#000000' title 'dopri5 planar adaptive', \
     'precision_plot.dat' index 27 using 2:3 with linespoints dt 1 pt 5 ps 0.8 lw 1.2 lc rgb '#000000' title 'dopri5 global adaptive'
set output 'precision_ordinary.png'
unset label 1
unset label 2
set title "Work-precision, the 140 ordinary rays only (time per ordinary ray): 28 of 28 families\nAMD EPYC, 2 cores, 1 thread"
plot 'precision_plot.dat' index 0 using 4:5 with linespoints dt 2 pt 6 ps 0.8 lw 2 lc rgb '#bcbd22' title 'kahanli8-grouped planar fixed', \
     'precision_plot.dat' index 1 using 4:5 with linespoints dt 1 pt 7 ps 0.8 lw 2 lc rgb '#bcbd22' title 'kahanli8-grouped planar hybrid', \
     'precision_plot.dat' index 2 using 4:5 with linespoints dt 2 pt 6 ps 0.8 lw 2 lc rgb '#1f77b4' title 'yoshida6-grouped planar fixed', \
     'precision_plot.dat' index 3 using 4:5 with linespoints dt 1 pt 7 ps 0.8 lw 2 lc rgb '#1f77b4' title 'yoshida6-grouped planar hybrid', \
     'precision_plot.dat' index 4 using 4:5 with linespoints dt 2 pt 6 ps 0.8 lw 2 lc rgb '#ff7f0e' title 'yoshida4-grouped planar fixed', \
     'precision_plot.dat' index 5 using 4:5 with linespoints dt 1 pt 7 ps 0.8 lw 2 lc rgb '#ff7f0e' title 'yoshida4-grouped planar hybrid', \
     'precision_plot.dat' index 6 using 4:5 with linespoints dt 2 pt 6 ps 0.8 lw 2 lc rgb '#2ca02c' title 'suzuki5-grouped planar fixed', \
     'precision_plot.dat' index 7 using 4:5 with linespoints dt 1 pt 7 ps 0.8 lw 2 lc rgb '#2ca02c' title 'suzuki5-grouped planar hybrid', \
     'precision_plot.dat' index 8 using 4:5 with linespoints dt 2 pt 6 ps 0.8 lw 2 lc rgb '#e377c2' title 'kahanli6-grouped planar fixed', \
     'precision_plot.dat' index 9 using 4:5 with linespoints dt 1 pt 7 ps 0.8 lw 2 lc rgb '#e377c2' title 'kahanli6-grouped planar hybrid', \
     'precision_plot.dat' index 10 using 4:5 with linespoints dt 2 pt 6 ps 0.8 lw 2 lc rgb '#8c564b' title 's2 planar fixed', \
     'precision_plot.dat' index 11 using 4:5 with linespoints dt 1 pt 7 ps 0.8 lw 2 lc rgb '#8c564b' title 's2 planar hybrid', \
     'precision_plot.dat' index 12 using 4:5 with linespoints dt 3 pt 8 ps 0.8 lw 1.2 lc rgb '#8c564b' title 's2 global fixed', \
     'precision_plot.dat' index 13 using 4:5 with linespoints dt 1 pt 9 ps 0.8 lw 1.2 lc rgb '#8c564b' title 's2 global hybrid', \
     'precision_plot.dat' index 14 using 4:5 with linespoints dt 2 pt 6 ps 0.8 lw 2 lc rgb '#9467bd' title 's4 planar fixed', \
     'precision_plot.dat' index 15 using 4:5 with linespoints dt 1 pt 7 ps 0.8 lw 2 lc rgb '#9467bd' title 's4 planar hybrid', \
     'precision_plot.dat' index 16 using 4:5 with linespoints dt 3 pt 8 ps 0.8 lw 1.2 lc rgb '#9467bd' title 's4 global fixed', \
     'precision_plot.dat' index 17 using 4:5 with linespoints dt 1 pt 9 ps 0.8 lw 1.2 lc rgb '#9467bd' title 's4 global hybrid', \
     'precision_plot.dat' index 18 using 4:5 with linespoints dt 2 pt 6 ps 0.8 lw 2 lc rgb '#d62728' title 'rk4 planar fixed', \
     'precision_plot.dat' index 19 using 4:5 with linespoints dt 1 pt 7 ps 0.8 lw 2 lc rgb '#d62728' title 'rk4 planar hybrid', \
     'precision_plot.dat' index 20 using 4:5 with linespoints dt 3 pt 8 ps 0.8 lw 1.2 lc rgb '#d62728' title 'rk4 global fixed', \
     'precision_plot.dat' index 21 using 4:5 with linespoints dt 1 pt 9 ps 0.8 lw 1.2 lc rgb '#d62728' title 'rk4 global hybrid', \
     'precision_plot.dat' index 22 using 4:5 with linespoints dt 2 pt 6 ps 0.8 lw 2 lc rgb '#17becf' title 'gl4 planar fixed', \
     'precision_plot.dat' index 23 using 4:5 with linespoints dt 1 pt 7 ps 0.8 lw 2 lc rgb '#17becf' title 'gl4 planar hybrid', \
     'precision_plot.dat' index 24 using 4:5 with linespoints dt 3 pt 8 ps 0.8 lw 1.2 lc rgb '#17becf' title 'gl4 global fixed', \
     'precision_plot.dat' index 25 using 4:5 with linespoints dt 1 pt 9 ps 0.8 lw 1.2 lc rgb '#17becf' title 'gl4 global hybrid', \
     'precision_plot.dat' index 26 using 4:5 with linespoints dt 1 pt 5 ps 0.8 lw 2 lc rgb '#000000' title 'dopri5 planar adaptive', \
     'precision_plot.dat' index 27 using 4:5 with linespoints dt 1 pt 5 ps 0.8 lw 1.2 lc rgb '#000000' title 'dopri5 global adaptive'
