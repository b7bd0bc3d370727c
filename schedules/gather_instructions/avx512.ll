; The sixteen-lane versions for AVX-512
; (x86-64-linux-avx-avx2-avx512-avx512_skylake-f16c-fma-sse41), linked beside
; avx2.ll: see schedules/gather_instructions.h and avx2.ll. gjp_voxelx16 reads
; sixteen lanes with one vgatherdps; gjp_line_pairx16 reads a window of 32
; floats with two dense loads and one vpermt2ps per neighbour;
; gjp_line_scatterx16 adds the column-shared transpose's rows into a window of
; its z line (schedules/line_scatter.h).
target datalayout = "e-m:e-p270:32:32-p271:32:32-p272:64:64-i64:64-f80:128-n8:16:32:64-S128"
target triple = "x86_64--linux-gnu"

define weak_odr <16 x float> @gjp_voxelx16(<16 x i64> %base, <16 x i32> %index) alwaysinline nounwind readonly {
  %base0 = extractelement <16 x i64> %base, i32 0
  %volume = inttoptr i64 %base0 to i8*
  %voxels = call <16 x float> @llvm.x86.avx512.mask.gather.dps.512(<16 x float> zeroinitializer, i8* %volume, <16 x i32> %index, <16 x i1> <i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true>, i32 4)
  ret <16 x float> %voxels
}

define weak_odr <16 x float> @gjp_line_pairx16(<16 x i64> %origin, <16 x i32> %a, <16 x float> %w_a, <16 x i32> %b, <16 x float> %w_b) alwaysinline nounwind readonly {
entry:
  %origin0 = extractelement <16 x i64> %origin, i32 0
  %line = inttoptr i64 %origin0 to float*
  ; The window starts at the lower of the end lanes' a (rows step one way in
  ; z), found in vector registers: one permute and one min.
  %final = shufflevector <16 x i32> %a, <16 x i32> undef, <16 x i32> <i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15>
  %ends = call <16 x i32> @llvm.smin.v16i32(<16 x i32> %a, <16 x i32> %final)
  %s = shufflevector <16 x i32> %ends, <16 x i32> undef, <16 x i32> zeroinitializer
  %start = extractelement <16 x i32> %ends, i32 0
  %at_a = sub <16 x i32> %a, %s
  %at_b = sub <16 x i32> %b, %s
  ; Both index vectors within the window 0 .. 31: no bit above the fifth
  ; set in either (one vptestmd).
  %at_ab = or <16 x i32> %at_a, %at_b
  %high = and <16 x i32> %at_ab, <i32 -32, i32 -32, i32 -32, i32 -32, i32 -32, i32 -32, i32 -32, i32 -32, i32 -32, i32 -32, i32 -32, i32 -32, i32 -32, i32 -32, i32 -32, i32 -32>
  %outside = icmp ne <16 x i32> %high, zeroinitializer
  %outside.bits = bitcast <16 x i1> %outside to i16
  %inside = icmp eq i16 %outside.bits, 0
  br i1 %inside, label %window, label %gather, !prof !0

window:
  %p0 = getelementptr inbounds float, float* %line, i32 %start
  %q0 = bitcast float* %p0 to <16 x float>*
  %w0 = load <16 x float>, <16 x float>* %q0, align 4
  %p1 = getelementptr inbounds float, float* %p0, i32 16
  %q1 = bitcast float* %p1 to <16 x float>*
  %w1 = load <16 x float>, <16 x float>* %q1, align 4
  %v_a = call <16 x float> @llvm.x86.avx512.vpermi2var.ps.512(<16 x float> %w0, <16 x i32> %at_a, <16 x float> %w1)
  %v_b = call <16 x float> @llvm.x86.avx512.vpermi2var.ps.512(<16 x float> %w0, <16 x i32> %at_b, <16 x float> %w1)
  br label %done

gather:
  %bytes = bitcast float* %line to i8*
  %g_a = call <16 x float> @llvm.x86.avx512.mask.gather.dps.512(<16 x float> zeroinitializer, i8* %bytes, <16 x i32> %a, <16 x i1> <i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true>, i32 4)
  %g_b = call <16 x float> @llvm.x86.avx512.mask.gather.dps.512(<16 x float> zeroinitializer, i8* %bytes, <16 x i32> %b, <16 x i1> <i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true, i1 true>, i32 4)
  br label %done

done:
  %x_a = phi <16 x float> [ %v_a, %window ], [ %g_a, %gather ]
  %x_b = phi <16 x float> [ %v_b, %window ], [ %g_b, %gather ]
  %p_a = fmul <16 x float> %x_a, %w_a
  %sum = call <16 x float> @llvm.fma.v16f32(<16 x float> %x_b, <16 x float> %w_b, <16 x float> %p_a)
  ret <16 x float> %sum
}

declare <16 x float> @llvm.x86.avx512.mask.gather.dps.512(<16 x float>, i8*, <16 x i32>, <16 x i1>, i32 immarg) nounwind readonly
declare <16 x i32> @llvm.smin.v16i32(<16 x i32>, <16 x i32>)
declare <16 x float> @llvm.fma.v16f32(<16 x float>, <16 x float>, <16 x float>)
declare <16 x float> @llvm.x86.avx512.vpermi2var.ps.512(<16 x float>, <16 x i32>, <16 x float>) nounwind readnone

; gjp_voxel_pair (avx2.ll) for sixteen lanes: each lane's pair one 64-bit
; load (vgatherdpd took 1.8x the time on the Zen 5 VM), the floors and the
; ceilings separated by vpermt2ps.
define weak_odr <16 x float> @gjp_voxel_pairx16(<16 x i64> %base, <16 x i32> %index, <16 x float> %w_fl, <16 x float> %w_cl) alwaysinline nounwind readonly {
  %base0 = extractelement <16 x i64> %base, i32 0
  %volume = inttoptr i64 %base0 to float*
  %g0.0 = call <8 x double> @gjp_pair_into_x16(<8 x double> undef, float* %volume, <16 x i32> %index, i32 0, i32 0)
  %g0.1 = call <8 x double> @gjp_pair_into_x16(<8 x double> %g0.0, float* %volume, <16 x i32> %index, i32 1, i32 1)
  %g0.2 = call <8 x double> @gjp_pair_into_x16(<8 x double> %g0.1, float* %volume, <16 x i32> %index, i32 2, i32 2)
  %g0.3 = call <8 x double> @gjp_pair_into_x16(<8 x double> %g0.2, float* %volume, <16 x i32> %index, i32 3, i32 3)
  %g0.4 = call <8 x double> @gjp_pair_into_x16(<8 x double> %g0.3, float* %volume, <16 x i32> %index, i32 4, i32 4)
  %g0.5 = call <8 x double> @gjp_pair_into_x16(<8 x double> %g0.4, float* %volume, <16 x i32> %index, i32 5, i32 5)
  %g0.6 = call <8 x double> @gjp_pair_into_x16(<8 x double> %g0.5, float* %volume, <16 x i32> %index, i32 6, i32 6)
  %g0.7 = call <8 x double> @gjp_pair_into_x16(<8 x double> %g0.6, float* %volume, <16 x i32> %index, i32 7, i32 7)
  %g1.0 = call <8 x double> @gjp_pair_into_x16(<8 x double> undef, float* %volume, <16 x i32> %index, i32 8, i32 0)
  %g1.1 = call <8 x double> @gjp_pair_into_x16(<8 x double> %g1.0, float* %volume, <16 x i32> %index, i32 9, i32 1)
  %g1.2 = call <8 x double> @gjp_pair_into_x16(<8 x double> %g1.1, float* %volume, <16 x i32> %index, i32 10, i32 2)
  %g1.3 = call <8 x double> @gjp_pair_into_x16(<8 x double> %g1.2, float* %volume, <16 x i32> %index, i32 11, i32 3)
  %g1.4 = call <8 x double> @gjp_pair_into_x16(<8 x double> %g1.3, float* %volume, <16 x i32> %index, i32 12, i32 4)
  %g1.5 = call <8 x double> @gjp_pair_into_x16(<8 x double> %g1.4, float* %volume, <16 x i32> %index, i32 13, i32 5)
  %g1.6 = call <8 x double> @gjp_pair_into_x16(<8 x double> %g1.5, float* %volume, <16 x i32> %index, i32 14, i32 6)
  %g1.7 = call <8 x double> @gjp_pair_into_x16(<8 x double> %g1.6, float* %volume, <16 x i32> %index, i32 15, i32 7)
  %f0 = bitcast <8 x double> %g0.7 to <16 x float>
  %f1 = bitcast <8 x double> %g1.7 to <16 x float>
  %v_fl = shufflevector <16 x float> %f0, <16 x float> %f1, <16 x i32> <i32 0, i32 2, i32 4, i32 6, i32 8, i32 10, i32 12, i32 14, i32 16, i32 18, i32 20, i32 22, i32 24, i32 26, i32 28, i32 30>
  %v_cl = shufflevector <16 x float> %f0, <16 x float> %f1, <16 x i32> <i32 1, i32 3, i32 5, i32 7, i32 9, i32 11, i32 13, i32 15, i32 17, i32 19, i32 21, i32 23, i32 25, i32 27, i32 29, i32 31>
  %m = fmul <16 x float> %v_fl, %w_fl
  %f = call <16 x float> @llvm.fma.v16f32(<16 x float> %v_cl, <16 x float> %w_cl, <16 x float> %m)
  ; (Where w_cl is 0 the ceiling is no neighbour: left out, not added as 0 *
  ; its value, which a NaN or Inf voxel above the floor would turn to NaN.)
  %used = fcmp une <16 x float> %w_cl, zeroinitializer
  %s = select <16 x i1> %used, <16 x float> %f, <16 x float> %m
  ret <16 x float> %s
}

; Lane `lane`'s pair (two floats from index[lane]) into element `slot`.
define internal <8 x double> @gjp_pair_into_x16(<8 x double> %v, float* %volume, <16 x i32> %index, i32 %lane, i32 %slot) alwaysinline nounwind readonly {
  %i = extractelement <16 x i32> %index, i32 %lane
  %p = getelementptr inbounds float, float* %volume, i32 %i
  %q = bitcast float* %p to double*
  %d = load double, double* %q, align 4
  %r = insertelement <8 x double> %v, double %d, i32 %slot
  ret <8 x double> %r
}

; gjp_line_scatter(origin, at, a, b): origin[at] += a, origin[at + 1] += b, the
; rows' values into one plane's z line in the column-shared transpose (the
; lowering pass of schedules/line_scatter.h). Sixteen lanes: where the rows'
; floors rise by at least one from lane to lane within a window of 32 (rows
; about a voxel apart, ascending), the window is read, the values expanded
; into their places (vexpandps by the mask of the floors, whose set bits are
; then the lanes in order; vcompressps first brings the lanes of the window's
; upper vector to the front), added and written back. Where the floors only
; do not fall (rows closer than a voxel: runs of lanes share a floor), each
; run's values are first summed into its last lane (a segmented scan of four
; steps) and those lanes compressed to the front, whose floors then rise:
; the same window. Elsewhere lane by lane.
define weak_odr <16 x i32> @gjp_line_scatterx16(<16 x i64> %origin, <16 x i32> %at, <16 x float> %a, <16 x float> %b) alwaysinline nounwind {
entry:
  %origin0 = extractelement <16 x i64> %origin, i32 0
  %line = inttoptr i64 %origin0 to float*
  %first = extractelement <16 x i32> %at, i32 0
  %first.v = insertelement <16 x i32> undef, i32 %first, i32 0
  %first.b = shufflevector <16 x i32> %first.v, <16 x i32> undef, <16 x i32> zeroinitializer
  %d = sub <16 x i32> %at, %first.b
  ; lane j+1 against lane j, and 31 against lane 15 (the window's last place
  ; is for lane 15's ceiling)
  %next = shufflevector <16 x i32> %d, <16 x i32> <i32 31, i32 31, i32 31, i32 31, i32 31, i32 31, i32 31, i32 31, i32 31, i32 31, i32 31, i32 31, i32 31, i32 31, i32 31, i32 31>, <16 x i32> <i32 1, i32 2, i32 3, i32 4, i32 5, i32 6, i32 7, i32 8, i32 9, i32 10, i32 11, i32 12, i32 13, i32 14, i32 15, i32 16>
  %rises = icmp sgt <16 x i32> %next, %d
  %rises.bits = bitcast <16 x i1> %rises to i16
  %window.fits = icmp eq i16 %rises.bits, -1
  br i1 %window.fits, label %window, label %runs.test, !prof !0

runs.test:
  ; floors that do not fall from lane to lane, lane 15's ceiling in the window
  %next.runs = shufflevector <16 x i32> %d, <16 x i32> <i32 30, i32 30, i32 30, i32 30, i32 30, i32 30, i32 30, i32 30, i32 30, i32 30, i32 30, i32 30, i32 30, i32 30, i32 30, i32 30>, <16 x i32> <i32 1, i32 2, i32 3, i32 4, i32 5, i32 6, i32 7, i32 8, i32 9, i32 10, i32 11, i32 12, i32 13, i32 14, i32 15, i32 16>
  %holds = icmp sge <16 x i32> %next.runs, %d
  %holds.bits = bitcast <16 x i1> %holds to i16
  %runs.fit = icmp eq i16 %holds.bits, -1
  br i1 %runs.fit, label %runs, label %lanes

runs:
  ; step k adds lane j - k's partial sum where that lane has lane j's floor
  ; (the runs are contiguous, so lane j then holds its run's sum up to j)
  %d.1 = shufflevector <16 x i32> <i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1>, <16 x i32> %d, <16 x i32> <i32 0, i32 16, i32 17, i32 18, i32 19, i32 20, i32 21, i32 22, i32 23, i32 24, i32 25, i32 26, i32 27, i32 28, i32 29, i32 30>
  %same.1 = icmp eq <16 x i32> %d.1, %d
  %a.from.1 = shufflevector <16 x float> zeroinitializer, <16 x float> %a, <16 x i32> <i32 0, i32 16, i32 17, i32 18, i32 19, i32 20, i32 21, i32 22, i32 23, i32 24, i32 25, i32 26, i32 27, i32 28, i32 29, i32 30>
  %b.from.1 = shufflevector <16 x float> zeroinitializer, <16 x float> %b, <16 x i32> <i32 0, i32 16, i32 17, i32 18, i32 19, i32 20, i32 21, i32 22, i32 23, i32 24, i32 25, i32 26, i32 27, i32 28, i32 29, i32 30>
  %a.add.1 = select <16 x i1> %same.1, <16 x float> %a.from.1, <16 x float> zeroinitializer
  %b.add.1 = select <16 x i1> %same.1, <16 x float> %b.from.1, <16 x float> zeroinitializer
  %a.run.1 = fadd <16 x float> %a, %a.add.1
  %b.run.1 = fadd <16 x float> %b, %b.add.1
  %d.2 = shufflevector <16 x i32> <i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1>, <16 x i32> %d, <16 x i32> <i32 0, i32 1, i32 16, i32 17, i32 18, i32 19, i32 20, i32 21, i32 22, i32 23, i32 24, i32 25, i32 26, i32 27, i32 28, i32 29>
  %same.2 = icmp eq <16 x i32> %d.2, %d
  %a.from.2 = shufflevector <16 x float> zeroinitializer, <16 x float> %a.run.1, <16 x i32> <i32 0, i32 1, i32 16, i32 17, i32 18, i32 19, i32 20, i32 21, i32 22, i32 23, i32 24, i32 25, i32 26, i32 27, i32 28, i32 29>
  %b.from.2 = shufflevector <16 x float> zeroinitializer, <16 x float> %b.run.1, <16 x i32> <i32 0, i32 1, i32 16, i32 17, i32 18, i32 19, i32 20, i32 21, i32 22, i32 23, i32 24, i32 25, i32 26, i32 27, i32 28, i32 29>
  %a.add.2 = select <16 x i1> %same.2, <16 x float> %a.from.2, <16 x float> zeroinitializer
  %b.add.2 = select <16 x i1> %same.2, <16 x float> %b.from.2, <16 x float> zeroinitializer
  %a.run.2 = fadd <16 x float> %a.run.1, %a.add.2
  %b.run.2 = fadd <16 x float> %b.run.1, %b.add.2
  %d.4 = shufflevector <16 x i32> <i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1>, <16 x i32> %d, <16 x i32> <i32 0, i32 1, i32 2, i32 3, i32 16, i32 17, i32 18, i32 19, i32 20, i32 21, i32 22, i32 23, i32 24, i32 25, i32 26, i32 27>
  %same.4 = icmp eq <16 x i32> %d.4, %d
  %a.from.4 = shufflevector <16 x float> zeroinitializer, <16 x float> %a.run.2, <16 x i32> <i32 0, i32 1, i32 2, i32 3, i32 16, i32 17, i32 18, i32 19, i32 20, i32 21, i32 22, i32 23, i32 24, i32 25, i32 26, i32 27>
  %b.from.4 = shufflevector <16 x float> zeroinitializer, <16 x float> %b.run.2, <16 x i32> <i32 0, i32 1, i32 2, i32 3, i32 16, i32 17, i32 18, i32 19, i32 20, i32 21, i32 22, i32 23, i32 24, i32 25, i32 26, i32 27>
  %a.add.4 = select <16 x i1> %same.4, <16 x float> %a.from.4, <16 x float> zeroinitializer
  %b.add.4 = select <16 x i1> %same.4, <16 x float> %b.from.4, <16 x float> zeroinitializer
  %a.run.4 = fadd <16 x float> %a.run.2, %a.add.4
  %b.run.4 = fadd <16 x float> %b.run.2, %b.add.4
  %d.8 = shufflevector <16 x i32> <i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1>, <16 x i32> %d, <16 x i32> <i32 0, i32 1, i32 2, i32 3, i32 4, i32 5, i32 6, i32 7, i32 16, i32 17, i32 18, i32 19, i32 20, i32 21, i32 22, i32 23>
  %same.8 = icmp eq <16 x i32> %d.8, %d
  %a.from.8 = shufflevector <16 x float> zeroinitializer, <16 x float> %a.run.4, <16 x i32> <i32 0, i32 1, i32 2, i32 3, i32 4, i32 5, i32 6, i32 7, i32 16, i32 17, i32 18, i32 19, i32 20, i32 21, i32 22, i32 23>
  %b.from.8 = shufflevector <16 x float> zeroinitializer, <16 x float> %b.run.4, <16 x i32> <i32 0, i32 1, i32 2, i32 3, i32 4, i32 5, i32 6, i32 7, i32 16, i32 17, i32 18, i32 19, i32 20, i32 21, i32 22, i32 23>
  %a.add.8 = select <16 x i1> %same.8, <16 x float> %a.from.8, <16 x float> zeroinitializer
  %b.add.8 = select <16 x i1> %same.8, <16 x float> %b.from.8, <16 x float> zeroinitializer
  %a.run.8 = fadd <16 x float> %a.run.4, %a.add.8
  %b.run.8 = fadd <16 x float> %b.run.4, %b.add.8
  ; each run's last lane, to the front (the others zero, their floor 0 already
  ; lane 0's, so the window's masks keep their bits)
  %after = shufflevector <16 x i32> %d, <16 x i32> <i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1, i32 -1>, <16 x i32> <i32 1, i32 2, i32 3, i32 4, i32 5, i32 6, i32 7, i32 8, i32 9, i32 10, i32 11, i32 12, i32 13, i32 14, i32 15, i32 16>
  %run.ends = icmp ne <16 x i32> %after, %d
  %d.runs = call <16 x i32> @llvm.x86.avx512.mask.compress.v16i32(<16 x i32> %d, <16 x i32> zeroinitializer, <16 x i1> %run.ends)
  %a.runs = call <16 x float> @llvm.x86.avx512.mask.compress.v16f32(<16 x float> %a.run.8, <16 x float> zeroinitializer, <16 x i1> %run.ends)
  %b.runs = call <16 x float> @llvm.x86.avx512.mask.compress.v16f32(<16 x float> %b.run.8, <16 x float> zeroinitializer, <16 x i1> %run.ends)
  br label %window

window:
  %dw = phi <16 x i32> [ %d, %entry ], [ %d.runs, %runs ]
  %aw = phi <16 x float> [ %a, %entry ], [ %a.runs, %runs ]
  %bw = phi <16 x float> [ %b, %entry ], [ %b.runs, %runs ]
  %bit = shl <16 x i32> <i32 1, i32 1, i32 1, i32 1, i32 1, i32 1, i32 1, i32 1, i32 1, i32 1, i32 1, i32 1, i32 1, i32 1, i32 1, i32 1>, %dw
  %mask = call i32 @llvm.vector.reduce.or.v16i32(<16 x i32> %bit)
  %ma.lo.i = trunc i32 %mask to i16
  %ma.hi.s = lshr i32 %mask, 16
  %ma.hi.i = trunc i32 %ma.hi.s to i16
  %mb = shl i32 %mask, 1
  %mb.lo.i = trunc i32 %mb to i16
  %mb.hi.s = lshr i32 %mb, 16
  %mb.hi.i = trunc i32 %mb.hi.s to i16
  %ma.lo = bitcast i16 %ma.lo.i to <16 x i1>
  %ma.hi = bitcast i16 %ma.hi.i to <16 x i1>
  %mb.lo = bitcast i16 %mb.lo.i to <16 x i1>
  %mb.hi = bitcast i16 %mb.hi.i to <16 x i1>
  ; The lanes whose place lies in the window's upper vector, to its front.
  %a.upper = icmp uge <16 x i32> %dw, <i32 16, i32 16, i32 16, i32 16, i32 16, i32 16, i32 16, i32 16, i32 16, i32 16, i32 16, i32 16, i32 16, i32 16, i32 16, i32 16>
  %b.upper = icmp uge <16 x i32> %dw, <i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15, i32 15>
  %a.up = call <16 x float> @llvm.x86.avx512.mask.compress.v16f32(<16 x float> %aw, <16 x float> zeroinitializer, <16 x i1> %a.upper)
  %b.up = call <16 x float> @llvm.x86.avx512.mask.compress.v16f32(<16 x float> %bw, <16 x float> zeroinitializer, <16 x i1> %b.upper)
  %ea.lo = call <16 x float> @llvm.x86.avx512.mask.expand.v16f32(<16 x float> %aw, <16 x float> zeroinitializer, <16 x i1> %ma.lo)
  %ea.hi = call <16 x float> @llvm.x86.avx512.mask.expand.v16f32(<16 x float> %a.up, <16 x float> zeroinitializer, <16 x i1> %ma.hi)
  %eb.lo = call <16 x float> @llvm.x86.avx512.mask.expand.v16f32(<16 x float> %bw, <16 x float> zeroinitializer, <16 x i1> %mb.lo)
  %eb.hi = call <16 x float> @llvm.x86.avx512.mask.expand.v16f32(<16 x float> %b.up, <16 x float> zeroinitializer, <16 x i1> %mb.hi)
  %p0 = getelementptr inbounds float, float* %line, i32 %first
  %q0 = bitcast float* %p0 to <16 x float>*
  %w0 = load <16 x float>, <16 x float>* %q0, align 4
  %p1 = getelementptr inbounds float, float* %p0, i32 16
  %q1 = bitcast float* %p1 to <16 x float>*
  %w1 = load <16 x float>, <16 x float>* %q1, align 4
  %s0.a = fadd <16 x float> %w0, %ea.lo
  %s0 = fadd <16 x float> %s0.a, %eb.lo
  %s1.a = fadd <16 x float> %w1, %ea.hi
  %s1 = fadd <16 x float> %s1.a, %eb.hi
  store <16 x float> %s0, <16 x float>* %q0, align 4
  store <16 x float> %s1, <16 x float>* %q1, align 4
  ret <16 x i32> zeroinitializer

lanes:
  %j = phi i32 [ 0, %runs.test ], [ %j.next, %lanes ]
  %at.j = extractelement <16 x i32> %at, i32 %j
  %a.j = extractelement <16 x float> %a, i32 %j
  %b.j = extractelement <16 x float> %b, i32 %j
  %pa = getelementptr inbounds float, float* %line, i32 %at.j
  %va = load float, float* %pa, align 4
  %sa = fadd float %va, %a.j
  store float %sa, float* %pa, align 4
  %pb = getelementptr inbounds float, float* %pa, i32 1
  %vb = load float, float* %pb, align 4
  %sb = fadd float %vb, %b.j
  store float %sb, float* %pb, align 4
  %j.next = add i32 %j, 1
  %more = icmp ult i32 %j.next, 16
  br i1 %more, label %lanes, label %done

done:
  ret <16 x i32> zeroinitializer
}

declare i32 @llvm.vector.reduce.or.v16i32(<16 x i32>)
declare <16 x float> @llvm.x86.avx512.mask.compress.v16f32(<16 x float>, <16 x float>, <16 x i1>) nounwind readnone
declare <16 x i32> @llvm.x86.avx512.mask.compress.v16i32(<16 x i32>, <16 x i32>, <16 x i1>) nounwind readnone
declare <16 x float> @llvm.x86.avx512.mask.expand.v16f32(<16 x float>, <16 x float>, <16 x i1>) nounwind readnone

; One lane (where Halide does not take the sixteen-lane version).
define weak_odr i32 @gjp_line_scatter(i64 %origin, i32 %at, float %a, float %b) alwaysinline nounwind {
  %line = inttoptr i64 %origin to float*
  %pa = getelementptr inbounds float, float* %line, i32 %at
  %va = load float, float* %pa, align 4
  %sa = fadd float %va, %a
  store float %sa, float* %pa, align 4
  %pb = getelementptr inbounds float, float* %pa, i32 1
  %vb = load float, float* %pb, align 4
  %sb = fadd float %vb, %b
  store float %sb, float* %pb, align 4
  ret i32 0
}

; The window is the common case (rows about a voxel apart in z).
!0 = !{!"branch_weights", i32 1000, i32 1}

; Halide 14's x86 runtime has floor and ceil for eight lanes only, so sixteen
; lanes took two vroundps each; these give one vrndscaleps.
define weak_odr <16 x float> @floor_f32x16(<16 x float> %x) alwaysinline nounwind readnone {
  %r = call <16 x float> @llvm.floor.v16f32(<16 x float> %x)
  ret <16 x float> %r
}

define weak_odr <16 x float> @ceil_f32x16(<16 x float> %x) alwaysinline nounwind readnone {
  %r = call <16 x float> @llvm.ceil.v16f32(<16 x float> %x)
  ret <16 x float> %r
}

declare <16 x float> @llvm.floor.v16f32(<16 x float>)
declare <16 x float> @llvm.ceil.v16f32(<16 x float>)
