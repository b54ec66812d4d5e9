tool
extends EditorPlugin

# Drives the Rhubarb Lip Sync TPI plugin (vendored in tests/integrations/godot_rhubarb_lipsync_tpi,
# MIT) in Debian's headless Godot 3 editor (godot3-server -e), with xsheet as its Rhubarb binary.
# Run by crates/cli/tests/rhubarb_godot.rs, which lays out the project and reads the result.
#
# Everything goes through the plugin's documented code API ("Calling functions by Code" in its
# README): the plugin instance is found by its group; run_rhubarb_lipsync() starts the binary
# (`-o <out>.tsv <audio> -r pocketSphinx -f tsv --extendedShapes GHX`, not waited for) and polls for
# the TSV file; import_deferred_lipsync() waits for that and reads the TSV into an Animation's
# Sprite:texture track, one key per TSV line, the texture chosen from the mouth library by the
# plugin's own Rhubarb-to-Preston-Blair table.
#
# Environment: XSHEET_EXE (the binary), XSHEET_JOBS (JSON: [[audio path, output folder], ...]),
# XSHEET_RESULT (where the JSON result goes). The result, per job: the keys as
# [time, Preston Blair name] and the animation's length; on any failure an "error" and exit 1.

const GROUP := "plugin rhubarb_lipsync_integration"
const NAMES := ["MBP", "etc", "E", "AI", "O", "U", "FV", "L", "rest"]

var result := {"jobs": []}
var jobs := []


func _enter_tree() -> void:
	call_deferred("_start")


func _fail(message: String) -> void:
	result["error"] = message
	_finish(1)


func _finish(code: int) -> void:
	var f := File.new()
	f.open(OS.get_environment("XSHEET_RESULT"), File.WRITE)
	f.store_string(to_json(result))
	f.close()
	print("godot_drive: done, exit ", code)
	get_tree().quit(code)


func _start() -> void:
	# The plugin waits for its TSV for at most 20 polls; if it gives up, nothing resumes us.
	get_tree().create_timer(600.0).connect("timeout", self, "_fail", ["timed out"])
	var plugins := get_tree().get_nodes_in_group(GROUP)
	if plugins.size() != 1 or not (plugins[0] is EditorPlugin):
		_fail("found %d nodes in group %s" % [plugins.size(), GROUP])
		return
	var parsed = JSON.parse(OS.get_environment("XSHEET_JOBS"))
	if parsed.error != OK:
		_fail("XSHEET_JOBS is not JSON")
		return
	jobs = parsed.result
	_next(plugins[0])


func _next(plugin: EditorPlugin) -> void:
	if jobs.empty():
		_finish(0)
		return
	var job: Array = jobs.pop_front()
	var audio: String = job[0]
	# The plugin's settings, as its settings popup would set them.
	plugin.Settings.rhubarb_lipsync.path = OS.get_environment("XSHEET_EXE")
	plugin.Settings.rhubarb_lipsync.recognizer = "pocketSphinx"
	plugin.Settings.output.path = job[1] + "/"
	plugin.Settings.file_checks.timer_sec = 1

	# The scene the plugin animates: a Sprite for the mouth, the voice, an AnimationPlayer.
	var root := Node2D.new()
	get_tree().root.add_child(root)
	var sprite := Sprite.new()
	sprite.name = "Mouth"
	root.add_child(sprite)
	var voice := AudioStreamPlayer.new()
	voice.name = "Voice"
	root.add_child(voice)
	var player := AnimationPlayer.new()
	root.add_child(player)
	player.root_node = player.get_path_to(root)
	var anim := Animation.new()
	anim.resource_name = "talk"
	player.add_animation("talk", anim)

	# A mouth library: one texture per Preston Blair name, told apart by a meta tag.
	var mouth_db := {}
	for name in NAMES:
		var tex := StreamTexture.new()
		tex.set_meta("mouth", name)
		mouth_db[name] = tex

	# The audio key the plugin's popup would make for the voice track, whose stream is the sound.
	var stream = _stream(audio)
	if stream == null:
		_fail("cannot load " + audio)
		return
	var audiokey := {"time": 0.0, "start_offset": 0.0, "end_offset": 0.0, "stream": stream}

	plugin.run_rhubarb_lipsync(audio, true, stream.get_length())
	var state = plugin.import_deferred_lipsync(audiokey, [sprite], voice, player, "talk", mouth_db)
	yield(state, "completed")

	var keys := []
	var track := anim.find_track(NodePath("Mouth:texture"))
	if track != -1:
		for i in anim.track_get_key_count(track):
			var value = anim.track_get_key_value(track, i)
			var mouth = value.get_meta("mouth") if value != null else null
			keys.append([anim.track_get_key_time(track, i), mouth])
	result["jobs"].append({"audio": audio, "keys": keys})
	root.queue_free()
	# Not from inside the plugin's timer callback, which still refers to its timer after we return.
	call_deferred("_next", plugin)


# The sound as an AudioStream whose resource path is the file (the plugin names its TSV after it).
func _stream(path: String):
	var f := File.new()
	if f.open(path, File.READ) != OK:
		return null
	var bytes := f.get_buffer(f.get_len())
	f.close()
	var stream
	if path.get_extension() == "ogg":
		stream = AudioStreamOGGVorbis.new()
		stream.data = bytes
	else:
		# 16-bit mono PCM: the samples after the 44-byte header of our fixtures' WAVs.
		stream = AudioStreamSample.new()
		stream.format = AudioStreamSample.FORMAT_16_BITS
		stream.mix_rate = bytes[24] + 256 * bytes[25]
		stream.data = bytes.subarray(44, bytes.size() - 1)
	stream.resource_path = path
	return stream
