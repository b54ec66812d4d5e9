//! Joins PNG files side by side into one contact sheet: `sheet OUT.png IN.png...` (for looking
//! at rendered frames).

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (out, inputs) = args.split_first().ok_or("usage: sheet OUT.png IN.png...")?;
    let images: Vec<image::RgbaImage> = inputs
        .iter()
        .map(|p| image::open(p).map(|i| i.to_rgba8()))
        .collect::<Result<_, _>>()?;
    let strip = xsheet_avatar::raster::join_strip(&images);
    strip.save(out)?;
    Ok(())
}
