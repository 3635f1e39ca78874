// Text drawn on pictures: glyph pixels stay inside their boxes, widths, title bars, legends, labels.
#include "sim/image_text.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace graspsim::sim {
namespace {

Image Blank(int w, int h, uint8_t grey = 255) {
  Image img;
  img.width = w;
  img.height = h;
  img.rgb.assign(3 * static_cast<size_t>(w) * h, grey);
  return img;
}

Rgb8 At(const Image& img, int u, int v) {
  const uint8_t* p = img.at(u, v);
  return {p[0], p[1], p[2]};
}

// the smallest box holding every pixel of colour c (width 0 when none)
TextBox Extent(const Image& img, Rgb8 c) {
  int u0 = img.width, v0 = img.height, u1 = -1, v1 = -1;
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u)
      if (At(img, u, v) == c) u0 = std::min(u0, u), v0 = std::min(v0, v), u1 = std::max(u1, u), v1 = std::max(v1, v);
  if (u1 < 0) return {};
  return {u0, v0, u1 - u0 + 1, v1 - v0 + 1};
}

size_t Count(const Image& img, Rgb8 c) {
  size_t n = 0;
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) n += At(img, u, v) == c;
  return n;
}

const Rgb8 kBlack{0, 0, 0}, kWhite{255, 255, 255}, kRed{200, 20, 30};

TEST(ImageText, WidthAndHeightCountCharactersAndScale) {
  EXPECT_EQ(TextWidth("", 1), 0);
  EXPECT_EQ(TextWidth("abc", 1), 3 * kGlyphWidth);
  EXPECT_EQ(TextWidth("abc", 2), 6 * kGlyphWidth);
  EXPECT_EQ(TextWidth("abc", 0), 3 * kGlyphWidth);  // scale below 1 counts as 1
  EXPECT_EQ(TextHeight(3), 3 * kGlyphHeight);
  // UTF-8: one cell per code point
  EXPECT_EQ(CharacterCount("5\u00b0 \u2014 \u00e9"), 6);
  EXPECT_EQ(TextWidth("\u2014", 2), 2 * kGlyphWidth);
  EXPECT_EQ(CharacterCount("\xff\xfe"), 2);  // malformed bytes: one cell each
  EXPECT_EQ(TextScaleFor(320, 240), 1);
  EXPECT_EQ(TextScaleFor(640, 480), 2);
  EXPECT_EQ(TextScaleFor(1280, 960), 2);
  EXPECT_EQ(TextScaleFor(1600, 1200), 3);
  EXPECT_TRUE(LabelsFit(320, 240));
  EXPECT_FALSE(LabelsFit(319, 480));
  EXPECT_FALSE(LabelsFit(640, 239));
}

TEST(ImageText, GlyphPixelsLieInsideTheReturnedBoxAndNowhereElse) {
  for (int scale : {1, 2, 3}) {
    Image img = Blank(200, 80);
    const std::string text = "Trial 7: held";
    const TextBox box = DrawText(img, 11, 17, text, kBlack, scale);
    EXPECT_EQ(box.x, 11);
    EXPECT_EQ(box.y, 17);
    EXPECT_EQ(box.width, TextWidth(text, scale));
    EXPECT_EQ(box.height, TextHeight(scale));
    size_t inside = 0, outside = 0, other = 0;
    for (int v = 0; v < img.height; ++v)
      for (int u = 0; u < img.width; ++u) {
        const Rgb8 c = At(img, u, v);
        if (c == kBlack) (box.Contains(u, v) ? inside : outside)++;
        other += c != kBlack && c != kWhite;
      }
    EXPECT_GT(inside, 100u * scale * scale) << scale;
    EXPECT_EQ(outside, 0u) << scale;
    EXPECT_EQ(other, 0u) << scale;  // no blending: glyph pixels are exactly the colour
    // each font pixel is a scale x scale square
    EXPECT_EQ(inside % (scale * scale), 0u) << scale;
  }
}

TEST(ImageText, WidthMatchesTheDrawnExtent) {
  // 'M' and 'W' of the 6x13 font touch the first and the fifth column of their cell (the sixth is
  // the gap between characters), and reach rows 2..10 of the 13
  for (int scale : {1, 2}) {
    Image img = Blank(300, 60);
    const std::string text = "MWMWMW";
    DrawText(img, 5, 5, text, kBlack, scale);
    const TextBox e = Extent(img, kBlack);
    EXPECT_EQ(e.x, 5);
    EXPECT_EQ(e.width, TextWidth(text, scale) - scale) << scale;  // all but the last gap column
    EXPECT_EQ(e.y, 5 + 2 * scale);
    EXPECT_EQ(e.height, 9 * scale);
  }
}

TEST(ImageText, TextIsClippedAtTheImageEdges) {
  Image img = Blank(20, 10);
  const TextBox box = DrawText(img, -7, -4, "HELLO WORLD", kBlack, 2);
  EXPECT_EQ(box.width, TextWidth("HELLO WORLD", 2));
  EXPECT_GT(Count(img, kBlack), 0u);
  EXPECT_EQ(img.rgb.size(), 3u * 20 * 10);
  Image far = Blank(20, 10);
  DrawText(far, 500, 500, "X", kBlack, 1);
  DrawText(far, -500, 3, "X", kBlack, 1);
  EXPECT_EQ(Count(far, kBlack), 0u);
}

TEST(ImageText, NonAsciiIsAQuestionMarkAndTheDegreeSignIsItsOwn) {
  Image q = Blank(40, 20), e = Blank(40, 20), d = Blank(40, 20), cjk = Blank(40, 20), bad = Blank(40, 20);
  DrawText(q, 2, 2, "?", kBlack, 1);
  DrawText(e, 2, 2, "\u00e9", kBlack, 1);    // é: Latin-1, but not in the embedded set
  DrawText(cjk, 2, 2, "\u6f22", kBlack, 1);  // a three-byte code point
  DrawText(bad, 2, 2, "\xc3", kBlack, 1);    // a lead byte cut short
  DrawText(d, 2, 2, "\u00b0", kBlack, 1);
  EXPECT_GT(Count(q, kBlack), 5u);
  EXPECT_EQ(q.rgb, e.rgb);
  EXPECT_EQ(q.rgb, cjk.rgb);
  EXPECT_EQ(q.rgb, bad.rgb);
  EXPECT_NE(q.rgb, d.rgb);
  EXPECT_GT(Count(d, kBlack), 5u);
  // a space draws nothing, and the same text draws the same pixels every time
  Image s = Blank(40, 20);
  DrawText(s, 2, 2, "   ", kBlack, 3);
  EXPECT_EQ(Count(s, kBlack), 0u);
  Image a = Blank(100, 20), b = Blank(100, 20);
  DrawText(a, 1, 1, "slip 1.2 mm", kRed, 1);
  DrawText(b, 1, 1, "slip 1.2 mm", kRed, 1);
  EXPECT_EQ(a.rgb, b.rgb);
}

TEST(ImageText, FillBoxBlendsAndClips) {
  Image img = Blank(10, 10, 100);
  FillBox(img, {-3, -3, 5, 5}, {200, 0, 50}, 1.0);  // clipped to 2x2
  EXPECT_EQ(Count(img, Rgb8{200, 0, 50}), 4u);
  FillBox(img, {5, 5, 2, 1}, {200, 200, 200}, 0.5);
  EXPECT_EQ(At(img, 5, 5), (Rgb8{150, 150, 150}));
  EXPECT_EQ(At(img, 6, 5), (Rgb8{150, 150, 150}));
  EXPECT_EQ(At(img, 7, 5), (Rgb8{100, 100, 100}));
  FillBox(img, {0, 0, 10, 10}, kBlack, 0.0);
  EXPECT_EQ(At(img, 9, 9), (Rgb8{100, 100, 100}));
}

TEST(ImageText, TitleBarRowsAreTheBarColourExceptGlyphPixels) {
  Image img = Blank(320, 100, 255);
  const Rgb8 bar{30, 30, 40}, ink{240, 240, 10};
  const TextBox box = DrawTitleBar(img, "grasps \u2014 part box", ink, bar, 2, 4);
  EXPECT_EQ(box.x, 0);
  EXPECT_EQ(box.y, 0);
  EXPECT_EQ(box.width, 320);
  EXPECT_EQ(box.height, TextHeight(2) + 8);
  size_t glyph = 0;
  for (int v = 0; v < box.height; ++v)
    for (int u = 0; u < img.width; ++u) {
      const Rgb8 c = At(img, u, v);
      ASSERT_TRUE(c == bar || c == ink) << u << "," << v;
      glyph += c == ink;
    }
  EXPECT_GT(glyph, 300u);
  // the glyphs start at the padding and stay off the bar's edge rows
  const TextBox e = Extent(img, ink);
  EXPECT_GE(e.x, 4);
  EXPECT_GE(e.y, 4);
  EXPECT_LE(e.y + e.height, box.height - 4);
  // below the bar the picture is untouched
  for (int v = box.height; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) ASSERT_EQ(At(img, u, v), kWhite);
}

TEST(ImageText, ATitleTooWideIsDrawnSmallerThenCut) {
  // 30 characters at scale 2 need 360 px: on 200 px the scale drops to 1 (180 px fits)
  Image img = Blank(200, 40);
  const std::string title(30, 'x');
  const TextBox box = DrawTitleBar(img, title, kBlack, kWhite, 2, 2);
  EXPECT_EQ(box.height, TextHeight(1) + 4);
  EXPECT_LE(Extent(img, kBlack).width, 196);
  // 60 characters do not fit at scale 1 either: cut to 32 cells ("..." included), inside the bar
  Image cut = Blank(200, 40);
  DrawTitleBar(cut, std::string(60, 'x'), kBlack, kWhite, 1, 2);
  const TextBox e = Extent(cut, kBlack);
  EXPECT_GE(e.x, 2);
  EXPECT_LE(e.x + e.width, 198);
  EXPECT_GT(e.width, 150);
}

TEST(ImageText, LegendRowsHoldASwatchOfEachColour) {
  Image img = Blank(400, 300, 255);
  const std::vector<LegendEntry> entries = {{{230, 20, 20}, "thumb point"}, {{20, 60, 240}, "finger point"}};
  const TextBox box = DrawLegend(img, entries, Corner::kBottomLeft, kBlack, {250, 250, 200}, 2, 6, 1.0);
  EXPECT_EQ(box.x, 6);
  EXPECT_EQ(box.y + box.height, 300 - 6);
  const int swatch = TextHeight(2) - 4;
  for (const auto& e : entries) {
    // the swatch's inside: (swatch - 2)^2 pixels of the colour, all inside the legend's box
    EXPECT_EQ(Count(img, e.swatch), static_cast<size_t>((swatch - 2) * (swatch - 2)));
    const TextBox x = Extent(img, e.swatch);
    EXPECT_TRUE(box.Contains(x.x, x.y) && box.Contains(x.x + x.width - 1, x.y + x.height - 1));
  }
  // the swatch of the first row lies above that of the second
  EXPECT_LT(Extent(img, entries[0].swatch).y, Extent(img, entries[1].swatch).y);
  // nothing outside the box changed
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u)
      if (!box.Contains(u, v)) {
        ASSERT_EQ(At(img, u, v), kWhite) << u << "," << v;
      }
  // the box holds the longest label
  EXPECT_GE(box.width, TextWidth("finger point", 2) + swatch);
  // a top-right legend below a 30-row bar
  Image tr = Blank(400, 300, 255);
  const TextBox b2 = DrawLegend(tr, entries, Corner::kTopRight, kBlack, {250, 250, 200}, 1, 5, 1.0, 30);
  EXPECT_EQ(b2.x + b2.width, 395);
  EXPECT_EQ(b2.y, 35);
  EXPECT_EQ(DrawLegend(tr, {}, Corner::kTopLeft, kBlack, kWhite, 1, 5).width, 0);
}

TEST(ImageText, LabelsSitBesideTheProjectedPointInsideTheImage) {
  const Camera cam = MakeCamera(LookAt({0, 0, 0}, {0, 0, 1}, {0, -1, 0}), 200, 100);
  Image img = Blank(200, 100);
  const Eigen::Vector3d p(0.0, 0.0, 2.0);  // the image centre
  const Eigen::Vector2d uv = ProjectToPixel(cam, p);
  const auto box = DrawLabelAt(img, cam, p, "3", kBlack, {255, 255, 0}, 1, 1, 4);
  ASSERT_TRUE(box.has_value());
  EXPECT_NEAR(box->x, uv.x() + 4, 1.0);
  EXPECT_NEAR(box->y + box->height / 2.0, uv.y() - 4, 1.5);
  const TextBox ink = Extent(img, kBlack);
  EXPECT_TRUE(box->Contains(ink.x, ink.y) && box->Contains(ink.x + ink.width - 1, ink.y + ink.height - 1));
  // near the right edge the label moves inside; behind the camera or outside the image: nothing
  Image edge = Blank(200, 100);
  const Eigen::Vector3d right(0.99 * (199 - cam.cx) / cam.fx * 2.0, 0.0, 2.0);
  const auto b = DrawLabelAt(edge, cam, right, "12", kBlack, {255, 255, 0}, 2, 2, 6);
  ASSERT_TRUE(b.has_value());
  EXPECT_LE(b->x + b->width, 200);
  Image none = Blank(200, 100);
  EXPECT_FALSE(DrawLabelAt(none, cam, {0, 0, -2}, "x", kBlack, kWhite, 1, 1, 2).has_value());
  EXPECT_FALSE(DrawLabelAt(none, cam, {5, 0, 1}, "x", kBlack, kWhite, 1, 1, 2).has_value());
  EXPECT_EQ(Count(none, kBlack), 0u);
  // not above row `top`
  Image below = Blank(200, 100);
  const Eigen::Vector3d high(0.0, (2 - cam.cy) / cam.fy * 2.0, 2.0);
  const auto c = DrawLabelAt(below, cam, high, "7", kBlack, kWhite, 1, 1, 2, 1.0, 20);
  ASSERT_TRUE(c.has_value());
  EXPECT_GE(c->y, 20);
}

TEST(ImageText, RendererColoursRoundToBytes) {
  EXPECT_EQ(ToRgb8({0.f, 0.5f, 1.f}), (Rgb8{0, 128, 255}));
  EXPECT_EQ(ToRgb8({-1.f, 2.f, 0.1f}), (Rgb8{0, 255, 26}));
}

}  // namespace
}  // namespace graspsim::sim
