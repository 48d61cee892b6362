# The service's memory over a punctual-bench-load run (its --rss-csv), as a PNG:
#   gnuplot -e "csv='rss.csv'; png='rss.png'" tests/perf/load/memory.gp
# Optional: title='...'; csv2='other.csv' to draw a second run's RSS and malloc in use
# beside the first one's in the top panel, label='...' and label2='...' naming the two runs
# (the lower panel shows the first run).
# Top: RSS, its anonymous part and what malloc holds (in use, free inside the heap), MiB;
# the warm-up shaded. Bottom: what the service holds, from its /metrics: task rows and
# history records of the write-behind store's copy, tasks in flight (thousands).
if (!exists("csv")) { print "usage: gnuplot -e \"csv='FILE.csv'; png='FILE.png'\" memory.gp"; exit status 1 }
if (!exists("png")) png = csv . ".png"
if (!exists("title")) title = "punctual-service memory over the run"
if (!exists("label")) label = "first run"
if (!exists("label2")) label2 = "second run"

set terminal pngcairo size 1200,900 font "DejaVu Sans,11"
set output png
set datafile separator comma
set key autotitle columnhead

# The end of the warm-up: the first steady sample (column 2).
stats csv using (strcol(2) eq "steady" ? $1 : 1/0) nooutput
warm_min = STATS_min / 60.0
stats csv using ($1 / 60.0) nooutput
end_min = STATS_max
if (exists("csv2")) { stats csv2 using ($1 / 60.0) nooutput; end_min = (STATS_max > end_min ? STATS_max : end_min) }

set multiplot layout 2,1 title title font ",13"
set grid
set xrange [0:end_min]
set object 1 rectangle from 0, graph 0 to warm_min, graph 1 behind fillcolor rgb "#eeeeee" fillstyle solid noborder

set ylabel "MiB"
set key at graph 0.06, graph 0.98 left top box opaque
set yrange [0:*]
set format x ""
set lmargin 10
set bmargin 1
set label 1 "warm-up" at warm_min / 2, graph 0.95 center textcolor rgb "#777777"
if (exists("csv2")) {
  plot csv using ($1/60):3 with lines lw 2 lc rgb "#1f77b4" title "RSS, " . label, \
       csv using ($1/60):4 with lines lw 1 lc rgb "#1f77b4" dt 2 title "RSS anonymous, " . label, \
       csv using ($1/60):16 with lines lw 1 lc rgb "#2ca02c" title "malloc in use, " . label, \
       csv using ($1/60):17 with lines lw 1 lc rgb "#9467bd" title "malloc free in heap, " . label, \
       csv2 using ($1/60):3 with lines lw 2 lc rgb "#d62728" title "RSS, " . label2, \
       csv2 using ($1/60):16 with lines lw 1 lc rgb "#ff7f0e" title "malloc in use, " . label2
} else {
  plot csv using ($1/60):3 with lines lw 2 lc rgb "#1f77b4" title "RSS", \
       csv using ($1/60):4 with lines lw 1 lc rgb "#1f77b4" dt 2 title "RSS, anonymous", \
       csv using ($1/60):16 with lines lw 1 lc rgb "#2ca02c" title "malloc in use", \
       csv using ($1/60):17 with lines lw 1 lc rgb "#9467bd" title "malloc free in heap"
}
unset label 1

set tmargin 1
set bmargin 4
set format x "%g"
set xlabel "minutes since the fleet started"
set ylabel "thousands"
set key default
set key right center box opaque
if (exists("csv2")) set key title "the " . label . " run (" . label2 . ": the same)"
plot csv using ($1/60):($13/1000) with lines lw 2 lc rgb "#1f77b4" title "task rows in the store's memory", \
     csv using ($1/60):($14/1000) with lines lw 2 lc rgb "#d62728" title "main-history records in memory", \
     csv using ($1/60):($11/1000) with lines lw 1 lc rgb "#2ca02c" title "tasks in flight", \
     csv using ($1/60):($15/1000) with lines lw 1 lc rgb "#9467bd" title "auxiliary records in memory"
unset multiplot
