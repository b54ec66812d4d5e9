// A stand-in for the part of Magix Vegas's scripting API (namespace ScriptPortal.Vegas) that
// Rhubarb's "Import Rhubarb.cs" calls, so that script's own XML reading can be compiled and run
// with Mono, unchanged. Ours, not Magix's: Vegas is proprietary and Windows-only. It holds no
// logic of the script: each member only records what the script asked the host to do (the
// project settings, the events it added to its tracks, the media files it opened), for
// VegasDrive.cs to print. Only the members the script uses exist.
using System.Collections.Generic;

namespace ScriptPortal.Vegas {
	public enum VideoFieldOrder { ProgressiveScan, UpperFieldFirst, LowerFieldFirst }

	// A time on the timeline, kept in seconds (Vegas keeps it in its own units).
	public class Timecode {
		public readonly double Seconds;
		// Here a long counts 100 ns steps (the script only ever passes 0).
		public Timecode(long nanos) { Seconds = nanos / 1e7; }
		private Timecode(double seconds, bool _) { Seconds = seconds; }
		public static Timecode FromSeconds(double seconds) { return new Timecode(seconds, true); }
		public static Timecode operator -(Timecode a, Timecode b) {
			return new Timecode(a.Seconds - b.Seconds, true);
		}
	}

	public class MediaStream {
		public readonly Media Media;
		public MediaStream(Media media) { Media = media; }
	}
	public class VideoStream : MediaStream { public VideoStream(Media m) : base(m) {} }
	public class AudioStream : MediaStream { public AudioStream(Media m) : base(m) {} }

	public class Media {
		public static readonly List<Media> Opened = new List<Media>();
		public readonly string Path;
		public Media(string path) { Path = path; Opened.Add(this); }
		// The real host measures the file; this stand-in does not decode audio.
		public Timecode Length { get { return new Timecode(0); } }
		public VideoStream GetVideoStreamByIndex(int index) { return new VideoStream(this); }
		public AudioStream GetAudioStreamByIndex(int index) { return new AudioStream(this); }
	}

	public class TrackEvent {
		public readonly Timecode Start;
		public readonly Timecode Length;
		public readonly List<MediaStream> Takes = new List<MediaStream>();
		public TrackEvent(Timecode start, Timecode length) { Start = start; Length = length; }
		public void AddTake(MediaStream stream) { Takes.Add(stream); }
	}
	public class VideoEvent : TrackEvent { public VideoEvent(Timecode s, Timecode l) : base(s, l) {} }
	public class AudioEvent : TrackEvent { public AudioEvent(Timecode s, Timecode l) : base(s, l) {} }

	public class Track {
		public readonly List<TrackEvent> Events = new List<TrackEvent>();
	}
	public class VideoTrack : Track {
		public VideoEvent AddVideoEvent(Timecode start, Timecode length) {
			VideoEvent e = new VideoEvent(start, length);
			Events.Add(e);
			return e;
		}
	}
	public class AudioTrack : Track {
		public AudioEvent AddAudioEvent(Timecode start, Timecode length) {
			AudioEvent e = new AudioEvent(start, length);
			Events.Add(e);
			return e;
		}
	}

	public class ProjectVideoProperties {
		public int Width;
		public int Height;
		public double FrameRate;
		public VideoFieldOrder FieldOrder;
		public double PixelAspectRatio;
	}

	public class Project {
		// As in Vegas, a new project becomes the open one.
		public static Project Current;
		public readonly ProjectVideoProperties Video = new ProjectVideoProperties();
		public readonly List<Track> Tracks = new List<Track>();
		public Project(bool promptSave, bool showDialog) { Current = this; }
		public VideoTrack AddVideoTrack() { VideoTrack t = new VideoTrack(); Tracks.Add(t); return t; }
		public AudioTrack AddAudioTrack() { AudioTrack t = new AudioTrack(); Tracks.Add(t); return t; }
	}

	public class Vegas {
		public Project Project { get { return Project.Current; } }
	}
}
