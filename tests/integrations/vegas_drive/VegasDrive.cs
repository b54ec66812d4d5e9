// Runs the import of Rhubarb's "Import Rhubarb.cs" (Magix Vegas script, vendored unchanged in
// tests/integrations/rhubarb_vegas) on a Rhubarb XML file, with ScriptPortal.Vegas.cs standing in
// for Vegas. Run by crates/cli/tests/rhubarb_readers.rs:
//
//     mono VegasDrive.exe <result.xml> <folder for the mouth images>
//
// It does what the script's dialog does when OK is pressed: fills its Config (the XML file, one
// image of the mouth chart, frame rate 100, the default) and calls its EntryPoint.Import (private,
// so through reflection; the dialog itself needs a display). The mouth chart is one PNG per shape,
// `mouth-<shape>.png`, as its README asks. Then it prints what the script built, one line each:
//   video <start s> <length s> <image file>
//   audio <start s> <sound file>
//   size <width> <height> <frame rate>
using System;
using System.Drawing;
using System.Drawing.Imaging;
using System.IO;
using System.Globalization;
using System.Reflection;
using ScriptPortal.Vegas;

public static class VegasDrive {
	public static int Main(string[] args) {
		string xml = args[0];
		string images = args[1];
		foreach (string shape in new[] { "A", "B", "C", "D", "E", "F", "G", "H", "X" }) {
			using (Bitmap b = new Bitmap(4, 3)) {
				b.Save(Path.Combine(images, "mouth-" + shape + ".png"), ImageFormat.Png);
			}
		}
		Config config = new Config();
		config.XmlFile = xml;
		config.OneImageFile = Path.Combine(images, "mouth-X.png");
		MethodInfo import = typeof(EntryPoint).GetMethod("Import", BindingFlags.NonPublic | BindingFlags.Instance);
		try {
			import.Invoke(new EntryPoint(), new object[] { config, new Vegas() });
		} catch (TargetInvocationException e) {
			Console.Error.WriteLine("Import failed: " + e.InnerException.Message);
			return 1;
		}
		CultureInfo inv = CultureInfo.InvariantCulture;
		Project p = Project.Current;
		foreach (Track track in p.Tracks) {
			foreach (TrackEvent e in track.Events) {
				string file = e.Takes.Count == 1 ? e.Takes[0].Media.Path : "?";
				if (e is VideoEvent) {
					Console.WriteLine(string.Format(inv, "video {0:R} {1:R} {2}", e.Start.Seconds, e.Length.Seconds, file));
				} else {
					Console.WriteLine(string.Format(inv, "audio {0:R} {1}", e.Start.Seconds, file));
				}
			}
		}
		Console.WriteLine(string.Format(inv, "size {0} {1} {2:R}", p.Video.Width, p.Video.Height, p.Video.FrameRate));
		return 0;
	}
}
