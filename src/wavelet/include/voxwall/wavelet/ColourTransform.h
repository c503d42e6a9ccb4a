// voxwall/wavelet/ColourTransform.h — the reversible colour transform (RCT) of JPEG 2000 lossless.
//
//     Y  = floor((R + 2G + B) / 4)      Cb = B - G      Cr = R - G
//     G  = Y - floor((Cb + Cr) / 4)     R  = Cr + G     B  = Cb + G
//
// Exactly reversible on integers (floor is an arithmetic shift). For 8-bit R, G, B, Y is in
// 0..255 and Cb, Cr in -255..255 (9 bits, signed): the wavelet keeps them in int16_t coefficients
// (details of a 511-wide range stay within +-2044) and the coefficient codec codes the chroma
// low-pass zig-zag mapped in two byte planes, as it codes details (CoefficientCodec.h).
#pragma once

namespace voxwall::wavelet {

template <class C>
inline void rctForward(C r, C g, C b, C& y, C& cb, C& cr) {
    y = C((int(r) + 2 * int(g) + int(b)) >> 2);
    cb = C(b - g);
    cr = C(r - g);
}

template <class C>
inline void rctInverse(C y, C cb, C cr, C& r, C& g, C& b) {
    g = C(int(y) - ((int(cb) + int(cr)) >> 2));
    r = C(cr + g);
    b = C(cb + g);
}

}  // namespace voxwall::wavelet
