#pragma once
/// Text on rendered pictures (sim::Image, sim/render.h), drawn on the RGB
/// buffer after rendering: no GL. An embedded 6x13 bitmap font (the X11
/// misc-fixed "6x13", public domain), printable ASCII 32..126 plus the degree
/// sign and the em dash; the text is UTF-8 and any other code point is drawn
/// as '?'. Every glyph is a cell of kGlyphWidth x kGlyphHeight font pixels,
/// each font pixel a `scale` x `scale` square of image pixels; anything outside
/// the image is clipped. Output depends only on the arguments (integer
/// arithmetic), so pictures are identical from run to run.
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sim/render.h"

namespace graspsim::sim {

/// An 8-bit colour.
struct Rgb8 {
  uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb8& o) const { return r == o.r && g == o.g && b == o.b; }
  bool operator!=(const Rgb8& o) const { return !(*this == o); }
};
/// A renderer colour (components in [0, 1], clamped) as 8 bits, rounded.
Rgb8 ToRgb8(const Eigen::Vector3f& rgb);

constexpr int kGlyphWidth = 6;    ///< font pixels per character cell, horizontally
constexpr int kGlyphHeight = 13;  ///< font pixels per character cell, vertically (one line)

/// A pixel rectangle: columns x .. x + width - 1, rows y .. y + height - 1.
struct TextBox {
  int x = 0, y = 0, width = 0, height = 0;
  bool Contains(int u, int v) const { return u >= x && u < x + width && v >= y && v < y + height; }
};

/// Number of characters (UTF-8 code points; a malformed byte counts as one) in `text`.
int CharacterCount(std::string_view text);
/// Width in pixels of one line of `text` at `scale`: kGlyphWidth * scale per character.
int TextWidth(std::string_view text, int scale = 1);
/// Height in pixels of one line at `scale`: kGlyphHeight * scale.
int TextHeight(int scale = 1);

/// The text scale for a picture of this size: 1 below 640x480, 2 from
/// 640x480, 3 from 1600x1200.
int TextScaleFor(int width, int height);

/// Whether a picture of this size gets text at all: from 320x240 on (below
/// that, a title bar and a legend would cover too much of it).
bool LabelsFit(int width, int height);

/// Draws one line of `text` with the top-left corner of its first cell at
/// pixel (x, y): only the glyphs' pixels are set, the rest of the box is left
/// as it is. Returns the box of the whole line, {x, y, TextWidth, TextHeight}
/// (which may reach outside the image). Scale below 1 counts as 1.
TextBox DrawText(Image& image, int x, int y, std::string_view text, Rgb8 rgb, int scale = 1);

/// Fills `box` (clipped to the image) with `rgb` blended over the picture:
/// opacity 1 replaces the pixels, 0 leaves them (in 1/256 steps).
void FillBox(Image& image, const TextBox& box, Rgb8 rgb, double opacity = 1.0);

/// Draws `text` at (x, y) on a box of `background` that reaches `pad` pixels
/// beyond the text on every side; returns that box.
TextBox DrawTextOnBox(Image& image, int x, int y, std::string_view text, Rgb8 text_rgb, Rgb8 background, int scale,
                      int pad, double opacity = 1.0);

/// A bar across the whole width at the top of the picture, filled with `bar`
/// (opaque), one line of text in it left aligned at `pad` pixels from its left
/// and top edge; the bar is TextHeight(scale) + 2 * pad high. When the text
/// is wider than the picture the scale is lowered (down to 1) and then the
/// text is cut with "..." so that it fits. Returns the bar's box.
TextBox DrawTitleBar(Image& image, std::string_view title, Rgb8 text_rgb, Rgb8 bar, int scale, int pad);

/// Makes room for a title bar `bar_height_px` high on a framing camera: the view a little smaller
/// (focal lengths x 0.85) and centred below the bar.
void LeaveRoomForTitleBar(Camera& camera, int bar_height_px);

/// One row of a legend: a square swatch of the colour and its label.
struct LegendEntry {
  Rgb8 swatch;
  std::string label;
};
enum class Corner { kTopLeft, kTopRight, kBottomLeft, kBottomRight };

/// A legend in a corner of the picture, `margin` pixels from its edges (and
/// below `top` rows, e.g. a title bar, for the top corners): a box of
/// `background` blended at `opacity`, one row per entry, each a swatch
/// TextHeight(scale) - 2 * scale pixels square with a 1-pixel outline of
/// `text_rgb`, then the label. Returns the box (empty for no entries).
TextBox DrawLegend(Image& image, const std::vector<LegendEntry>& entries, Corner corner, Rgb8 text_rgb, Rgb8 background,
                   int scale, int margin, double opacity = 0.85, int top = 0);

/// An arrow drawn on the picture, from pixel `from` to its head at `to` (image coordinates, as
/// sim::ProjectToPixel gives): a shaft `width` pixels wide and a head of two strokes `head` pixels
/// long, in `rgb` over a one-pixel outline of `outline`, clipped to the image. Nothing is drawn for a
/// non-finite end. head 0: a plain line. With from == to, a dot of diameter `width` + 2.
void DrawArrow(Image& image, const Eigen::Vector2d& from, const Eigen::Vector2d& to, Rgb8 rgb, Rgb8 outline, int width,
               int head);

/// A label beside a world point: `text` on a box (as DrawTextOnBox, `pad`),
/// its left edge `offset_px` right of and its centre `offset_px` above the
/// point's pixel (sim::ProjectToPixel), moved inside the image where it would
/// cross an edge, and not above row `top` (e.g. below a title bar). nullopt
/// (nothing drawn) when the point lies behind the camera or outside the image.
std::optional<TextBox> DrawLabelAt(Image& image, const Camera& camera, const Eigen::Vector3d& p_W,
                                   std::string_view text, Rgb8 text_rgb, Rgb8 background, int scale, int pad,
                                   int offset_px, double opacity = 1.0, int top = 0);

}  // namespace graspsim::sim
