; The sixteen-lane versions for AVX-512
; (x86-64-linux-avx-avx2-avx512-avx512_skylake-f16c-fma-sse41), linked beside
; avx2.ll: see schedules/gather_instructions.h and avx2.ll. gjp_voxelx16 reads
; sixteen lanes with one vgatherdps; gjp_line_pairx16 reads a window of 32
; floats with two dense loads and one vpermt2ps per neighbour.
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
