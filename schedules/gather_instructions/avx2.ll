; Neighbour reads for AVX2 (x86-64-linux-avx-avx2-f16c-fma-sse41): see
; schedules/gather_instructions.h. gjp_voxel(base, index) is base[index] for
; the float32 volume at address `base`; gjp_voxelx8 reads eight lanes with
; one vgatherdps (Halide passes the scalar base broadcast, as a vector).
target datalayout = "e-m:e-p270:32:32-p271:32:32-p272:64:64-i64:64-f80:128-n8:16:32:64-S128"
target triple = "x86_64--linux-gnu"

define weak_odr float @gjp_voxel(i64 %base, i32 %index) alwaysinline nounwind readonly {
  %volume = inttoptr i64 %base to float*
  %at = getelementptr inbounds float, float* %volume, i32 %index
  %voxel = load float, float* %at, align 4
  ret float %voxel
}

define weak_odr <8 x float> @gjp_voxelx8(<8 x i64> %base, <8 x i32> %index) alwaysinline nounwind readonly {
  %base0 = extractelement <8 x i64> %base, i32 0
  %volume = inttoptr i64 %base0 to i8*
  %voxels = call <8 x float> @llvm.x86.avx2.gather.d.ps.256(<8 x float> zeroinitializer, i8* %volume, <8 x i32> %index, <8 x float> <float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000>, i8 4)
  ret <8 x float> %voxels
}

declare <8 x float> @llvm.x86.avx2.gather.d.ps.256(<8 x float>, i8*, <8 x i32>, <8 x float>, i8 immarg) nounwind readonly

; gjp_voxel_pair(base, index, w_fl, w_cl) = w_fl base[index] + w_cl
; base[index + 1]: a z pair of the generic form where z never drives
; (gathered_z_pair in schedules/gather_instructions.h says why the ceiling
; is the next float). The vector version reads each lane's pair with one
; 64-bit load (as vgatherdpd the pairs took about 2x the time on the Zen 5
; VM) and separates the floors from the ceilings by permutes.
define weak_odr float @gjp_voxel_pair(i64 %base, i32 %index, float %w_fl, float %w_cl) alwaysinline nounwind readonly {
  %volume = inttoptr i64 %base to float*
  %p_fl = getelementptr inbounds float, float* %volume, i32 %index
  %v_fl = load float, float* %p_fl, align 4
  %p_cl = getelementptr inbounds float, float* %p_fl, i32 1
  %v_cl = load float, float* %p_cl, align 4
  %m = fmul float %v_fl, %w_fl
  %f = call float @llvm.fma.f32(float %v_cl, float %w_cl, float %m)
  %used = fcmp une float %w_cl, 0.0
  %s = select i1 %used, float %f, float %m
  ret float %s
}

define weak_odr <8 x float> @gjp_voxel_pairx8(<8 x i64> %base, <8 x i32> %index, <8 x float> %w_fl, <8 x float> %w_cl) alwaysinline nounwind readonly {
  %base0 = extractelement <8 x i64> %base, i32 0
  %volume = inttoptr i64 %base0 to float*
  %g0.0 = call <4 x double> @gjp_pair_into_x8(<4 x double> undef, float* %volume, <8 x i32> %index, i32 0, i32 0)
  %g0.1 = call <4 x double> @gjp_pair_into_x8(<4 x double> %g0.0, float* %volume, <8 x i32> %index, i32 1, i32 1)
  %g0.2 = call <4 x double> @gjp_pair_into_x8(<4 x double> %g0.1, float* %volume, <8 x i32> %index, i32 2, i32 2)
  %g0.3 = call <4 x double> @gjp_pair_into_x8(<4 x double> %g0.2, float* %volume, <8 x i32> %index, i32 3, i32 3)
  %g1.0 = call <4 x double> @gjp_pair_into_x8(<4 x double> undef, float* %volume, <8 x i32> %index, i32 4, i32 0)
  %g1.1 = call <4 x double> @gjp_pair_into_x8(<4 x double> %g1.0, float* %volume, <8 x i32> %index, i32 5, i32 1)
  %g1.2 = call <4 x double> @gjp_pair_into_x8(<4 x double> %g1.1, float* %volume, <8 x i32> %index, i32 6, i32 2)
  %g1.3 = call <4 x double> @gjp_pair_into_x8(<4 x double> %g1.2, float* %volume, <8 x i32> %index, i32 7, i32 3)
  %f0 = bitcast <4 x double> %g0.3 to <8 x float>
  %f1 = bitcast <4 x double> %g1.3 to <8 x float>
  %v_fl = shufflevector <8 x float> %f0, <8 x float> %f1, <8 x i32> <i32 0, i32 2, i32 4, i32 6, i32 8, i32 10, i32 12, i32 14>
  %v_cl = shufflevector <8 x float> %f0, <8 x float> %f1, <8 x i32> <i32 1, i32 3, i32 5, i32 7, i32 9, i32 11, i32 13, i32 15>
  %m = fmul <8 x float> %v_fl, %w_fl
  %f = call <8 x float> @llvm.fma.v8f32(<8 x float> %v_cl, <8 x float> %w_cl, <8 x float> %m)
  ; (Where w_cl is 0 the ceiling is no neighbour: left out, not added as 0 *
  ; its value, which a NaN or Inf voxel above the floor would turn to NaN.)
  %used = fcmp une <8 x float> %w_cl, zeroinitializer
  %s = select <8 x i1> %used, <8 x float> %f, <8 x float> %m
  ret <8 x float> %s
}

; Lane `lane`'s pair (two floats from index[lane]) into element `slot`.
define internal <4 x double> @gjp_pair_into_x8(<4 x double> %v, float* %volume, <8 x i32> %index, i32 %lane, i32 %slot) alwaysinline nounwind readonly {
  %i = extractelement <8 x i32> %index, i32 %lane
  %p = getelementptr inbounds float, float* %volume, i32 %i
  %q = bitcast float* %p to double*
  %d = load double, double* %q, align 4
  %r = insertelement <4 x double> %v, double %d, i32 %slot
  ret <4 x double> %r
}

; gjp_line_pair(origin, a, w_a, b, w_b) = w_a origin[a] + w_b origin[b]: a
; row's two z neighbours in one plane's line at `origin` (an internal buffer of
; the pipeline, addressed by the lowering pass of
; schedules/gather_instructions.h, which allocates it with two vectors of
; sixteen floats to spare past its end). The vector versions read a window of
; two vectors from the lower of the end lanes' a: where every lane's pair lies
; in it, two dense loads and permutes (vpermps and a blend); else vgatherdps.
define weak_odr float @gjp_line_pair(i64 %origin, i32 %a, float %w_a, i32 %b, float %w_b) alwaysinline nounwind readonly {
  %line = inttoptr i64 %origin to float*
  %pa = getelementptr inbounds float, float* %line, i32 %a
  %va = load float, float* %pa, align 4
  %pb = getelementptr inbounds float, float* %line, i32 %b
  %vb = load float, float* %pb, align 4
  %ma = fmul float %va, %w_a
  %s = call float @llvm.fma.f32(float %vb, float %w_b, float %ma)
  ret float %s
}

define weak_odr <8 x float> @gjp_line_pairx8(<8 x i64> %origin, <8 x i32> %a, <8 x float> %w_a, <8 x i32> %b, <8 x float> %w_b) alwaysinline nounwind readonly {
entry:
  %origin0 = extractelement <8 x i64> %origin, i32 0
  %line = inttoptr i64 %origin0 to float*
  ; The window starts at the lower of the end lanes' a (rows step one way in
  ; z), found in vector registers: one permute and one min.
  %final = shufflevector <8 x i32> %a, <8 x i32> undef, <8 x i32> <i32 7, i32 7, i32 7, i32 7, i32 7, i32 7, i32 7, i32 7>
  %ends = call <8 x i32> @llvm.smin.v8i32(<8 x i32> %a, <8 x i32> %final)
  %s = shufflevector <8 x i32> %ends, <8 x i32> undef, <8 x i32> zeroinitializer
  %start = extractelement <8 x i32> %ends, i32 0
  %at_a = sub <8 x i32> %a, %s
  %at_b = sub <8 x i32> %b, %s
  ; Both index vectors within the window 0 .. 15: no bit above the fourth
  ; set in either (one vptest).
  %at_ab = or <8 x i32> %at_a, %at_b
  %at_ab.q = bitcast <8 x i32> %at_ab to <4 x i64>
  %inside.i = call i32 @llvm.x86.avx.ptestz.256(<4 x i64> %at_ab.q, <4 x i64> <i64 -64424509456, i64 -64424509456, i64 -64424509456, i64 -64424509456>)
  %inside = icmp ne i32 %inside.i, 0
  br i1 %inside, label %window, label %gather, !prof !0

window:
  %p0 = getelementptr inbounds float, float* %line, i32 %start
  %q0 = bitcast float* %p0 to <8 x float>*
  %w0 = load <8 x float>, <8 x float>* %q0, align 4
  %p1 = getelementptr inbounds float, float* %p0, i32 8
  %q1 = bitcast float* %p1 to <8 x float>*
  %w1 = load <8 x float>, <8 x float>* %q1, align 4
  ; Bit 3 of an index (the upper vector) moved to the sign bit, which
  ; vblendvps reads.
  %v_a.lo = call <8 x float> @llvm.x86.avx2.permps(<8 x float> %w0, <8 x i32> %at_a)
  %v_a.hi = call <8 x float> @llvm.x86.avx2.permps(<8 x float> %w1, <8 x i32> %at_a)
  %v_a.upper.i = shl <8 x i32> %at_a, <i32 28, i32 28, i32 28, i32 28, i32 28, i32 28, i32 28, i32 28>
  %v_a.upper = bitcast <8 x i32> %v_a.upper.i to <8 x float>
  %v_a = call <8 x float> @llvm.x86.avx.blendv.ps.256(<8 x float> %v_a.lo, <8 x float> %v_a.hi, <8 x float> %v_a.upper)
  %v_b.lo = call <8 x float> @llvm.x86.avx2.permps(<8 x float> %w0, <8 x i32> %at_b)
  %v_b.hi = call <8 x float> @llvm.x86.avx2.permps(<8 x float> %w1, <8 x i32> %at_b)
  %v_b.upper.i = shl <8 x i32> %at_b, <i32 28, i32 28, i32 28, i32 28, i32 28, i32 28, i32 28, i32 28>
  %v_b.upper = bitcast <8 x i32> %v_b.upper.i to <8 x float>
  %v_b = call <8 x float> @llvm.x86.avx.blendv.ps.256(<8 x float> %v_b.lo, <8 x float> %v_b.hi, <8 x float> %v_b.upper)
  br label %done

gather:
  %bytes = bitcast float* %line to i8*
  %g_a = call <8 x float> @llvm.x86.avx2.gather.d.ps.256(<8 x float> zeroinitializer, i8* %bytes, <8 x i32> %a, <8 x float> <float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000>, i8 4)
  %g_b = call <8 x float> @llvm.x86.avx2.gather.d.ps.256(<8 x float> zeroinitializer, i8* %bytes, <8 x i32> %b, <8 x float> <float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000, float 0xFFFFFFFFE0000000>, i8 4)
  br label %done

done:
  %x_a = phi <8 x float> [ %v_a, %window ], [ %g_a, %gather ]
  %x_b = phi <8 x float> [ %v_b, %window ], [ %g_b, %gather ]
  %p_a = fmul <8 x float> %x_a, %w_a
  %sum = call <8 x float> @llvm.fma.v8f32(<8 x float> %x_b, <8 x float> %w_b, <8 x float> %p_a)
  ret <8 x float> %sum
}

declare i32 @llvm.x86.avx.ptestz.256(<4 x i64>, <4 x i64>) nounwind readnone
declare <8 x float> @llvm.x86.avx.blendv.ps.256(<8 x float>, <8 x float>, <8 x float>) nounwind readnone
declare float @llvm.fma.f32(float, float, float)
declare <8 x float> @llvm.fma.v8f32(<8 x float>, <8 x float>, <8 x float>)
declare <8 x i32> @llvm.smin.v8i32(<8 x i32>, <8 x i32>)
declare <8 x float> @llvm.x86.avx2.permps(<8 x float>, <8 x i32>) nounwind readnone

; The window is the common case (rows about a voxel apart in z).
!0 = !{!"branch_weights", i32 1000, i32 1}

