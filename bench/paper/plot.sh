#!/usr/bin/env bash
# Plots for docs/PAPER.md from bench/paper/results/*.tsv (gnuplot, pngcairo), and the tables:
#   bench/paper/plot.sh      -> docs/images/paper-*.png, $WORK/paper-tables.md
source "$(dirname "$0")/common.sh"
IMG=$ROOT/docs/images
DAT=$WORK/plot
mkdir -p "$IMG" "$DAT"
"$PY" "$PAPER_DIR/report.py" "$RESULTS" "$DAT" >"$WORK/paper-tables.md"
cd "$DAT"
common='set terminal pngcairo size 900,560 font "DejaVu Sans,11"; set grid; set key top right; set datafile missing "NaN"'
c_skull='lc rgb "#1b9e77"'; c_mand='lc rgb "#d95f02"'; c_toga='lc rgb "#7570b3"'; c_mri='lc rgb "#e7298a"'

gnuplot <<GP
$common
set output "$IMG/paper-table1.png"
set title "Table 1: preprocessing at octree depth 2, 2 wavelet levels (log scale)"
set style data histograms; set style histogram clustered gap 1; set style fill solid 0.85 border -1
set logscale y; set yrange [0.003:3000]; set ylabel "seconds"; set key top left
plot "table1.dat" using 2:xtic(1) title "paper: VolCon + Compress (Core2Duo, 2 GB)" lc rgb "#999999", \
     "" using 3 title "voxwall convert, wall" lc rgb "#d95f02", \
     "" using 4 title "voxwall convert, CPU (user+sys)" lc rgb "#fdb863", \
     "" using 5 title "zstd -1 -T0, wall" lc rgb "#7570b3", \
     "" using 6 title "cp, wall" lc rgb "#1b9e77"
GP

gnuplot <<GP
$common
set output "$IMG/paper-fig7a.png"
set multiplot layout 1,2 title "Fig. 7(a): mean time per tile with data (hiperwall; warm, mean of 2 runs; dashed: cold; llvmpipe at 64x40 px)"
set xlabel "octree depth"; set xrange [0.7:5.3]; set xtics 1
set ylabel "clip + load + upload + render, ms"; set title "total per tile (bars: range over runs)"
plot "fig7-skull-warm.dat" u 1:2:9:10 w yerrorlines lw 2 pt 7 $c_skull t "skull-sized", \
     "fig7-mandible-warm.dat" u 1:2:9:10 w yerrorlines lw 2 pt 5 $c_mand t "mandible-sized", \
     "fig7-toga-warm.dat" u 1:2:9:10 w yerrorlines lw 2 pt 9 $c_toga t "Toga-sized", \
     "fig7-mri-warm.dat" u 1:2:9:10 w yerrorlines lw 2 pt 13 $c_mri t "MRI head"
set ylabel "clip + load, ms"; set title "clip + load (no GL)"
plot "fig7-skull-warm.dat" u 1:3 w lp lw 2 pt 7 $c_skull t "skull-sized", \
     "fig7-mandible-warm.dat" u 1:3 w lp lw 2 pt 5 $c_mand t "mandible-sized", \
     "fig7-toga-warm.dat" u 1:3 w lp lw 2 pt 9 $c_toga t "Toga-sized", \
     "fig7-mri-warm.dat" u 1:3 w lp lw 2 pt 13 $c_mri t "MRI head", \
     "fig7-mandible-cold.dat" u 1:3 w lp lw 1 dt 2 pt 4 $c_mand t "mandible, cold cache", \
     "fig7-toga-cold.dat" u 1:3 w lp lw 1 dt 2 pt 8 $c_toga t "Toga, cold cache"
unset multiplot
GP

gnuplot <<GP
$common
set output "$IMG/paper-fig7b.png"
set multiplot layout 1,2 title "Fig. 7(b): detail shown over the tiles with data (16M-voxel texture per tile)"
set xlabel "octree depth"; set xrange [0.7:5.3]; set xtics 1
set ylabel "% of original voxels"; set title "percentage of original voxels"; set yrange [0:105]; set key center right
plot "fig7-skull-warm.dat" u 1:5 w lp lw 2 pt 7 $c_skull t "skull-sized", \
     "fig7-mandible-warm.dat" u 1:5 w lp lw 2 pt 5 $c_mand t "mandible-sized", \
     "fig7-toga-warm.dat" u 1:5 w lp lw 2 pt 9 $c_toga t "Toga-sized", \
     "fig7-mri-warm.dat" u 1:5 w lp lw 2 pt 13 $c_mri t "MRI head"
set ylabel "average wavelet level"; set title "average wavelet level (0 = full)"; set yrange [-0.1:3]
plot "fig7-skull-warm.dat" u 1:4 w lp lw 2 pt 7 $c_skull t "skull-sized", \
     "fig7-mandible-warm.dat" u 1:4 w lp lw 2 pt 5 $c_mand t "mandible-sized", \
     "fig7-toga-warm.dat" u 1:4 w lp lw 2 pt 9 $c_toga t "Toga-sized", \
     "fig7-mri-warm.dat" u 1:4 w lp lw 2 pt 13 $c_mri t "MRI head"
unset multiplot
GP

gnuplot <<GP
$common
set output "$IMG/paper-fig8a.png"
set multiplot layout 1,2 title "Fig. 8(a): load time vs wavelet level, mandible-sized (1024x1024x374), octree depth 3"
set xlabel "wavelet level"; set xrange [-0.3:3.3]; set xtics 1; set logscale y; set ylabel "seconds (whole command)"
set title "whole volume"
plot "fig8a-whole-warm.dat" u 1:2 w lp lw 2 pt 7 lc rgb "#d95f02" t "store, warm", \
     "fig8a-whole-cold.dat" u 1:2 w lp lw 2 pt 5 lc rgb "#7570b3" t "store, cold", \
     "fig8a-whole-warm-raw.dat" u 1:2 w l lw 2 dt 2 lc rgb "#d95f02" t "raw slice files, warm", \
     "fig8a-whole-cold-raw.dat" u 1:2 w l lw 2 dt 2 lc rgb "#7570b3" t "raw slice files, cold"
set title "subvolume 512x512x187 (1/8)"
plot "fig8a-box-warm.dat" u 1:2 w lp lw 2 pt 7 lc rgb "#d95f02" t "store, warm", \
     "fig8a-box-cold.dat" u 1:2 w lp lw 2 pt 5 lc rgb "#7570b3" t "store, cold", \
     "fig8a-box-warm-raw.dat" u 1:2 w l lw 2 dt 2 lc rgb "#d95f02" t "raw slice files, warm", \
     "fig8a-box-cold-raw.dat" u 1:2 w l lw 2 dt 2 lc rgb "#7570b3" t "raw slice files, cold"
unset multiplot
GP

gnuplot <<GP
$common
set output "$IMG/paper-fig8b.png"
set multiplot layout 1,2 title "Fig. 8(b): load time vs octree depth, levels 0..3 (solid: warm, dashed: cold)"
set xlabel "octree depth"; set xrange [0.7:5.3]; set xtics 1; set logscale y; set ylabel "seconds (whole command)"
set title "skull-sized 256x256x113, whole volume"
plot for [l=0:3] "fig8b-skull-warm.dat" u 1:(column(l+2)) w lp lw 2 pt 7 lc l+1 t sprintf("level %d", l), \
     for [l=0:3] "fig8b-skull-cold.dat" u 1:(column(l+2)) w lp lw 1 dt 2 pt 6 lc l+1 notitle
set title "mandible-sized, subvolume 512x512x187"
plot for [l=0:3] "fig8b-mandible-warm.dat" u 1:(column(l+2)) w lp lw 2 pt 7 lc l+1 t sprintf("level %d", l), \
     for [l=0:3] "fig8b-mandible-cold.dat" u 1:(column(l+2)) w lp lw 1 dt 2 pt 6 lc l+1 notitle
unset multiplot
GP
echo "plots in $IMG, tables in $WORK/paper-tables.md"
