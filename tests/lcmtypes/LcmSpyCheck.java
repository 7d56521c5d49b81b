// What lcm-spy does with each message of a log, without its window: the types come from the
// jars on CLASSPATH (lcm.spy.LCMTypeDatabase, lcm-spy's own lookup, which scans the CLASSPATH
// variable and the class path), each event's class is the one whose LCM_FINGERPRINT equals
// its first 8 bytes, and it is decoded with that class's DataInput constructor. This program
// is compiled against lcm.jar only: it knows the lasercam types by name, never by import, so
// that they can only come from the jar that CLASSPATH names.
//
//   CLASSPATH=lasercam_lcmtypes.jar java -Djava.awt.headless=true \
//     -cp lcm.jar:jchart2d.jar:lasercam_lcmtypes_spycheck.jar LcmSpyCheck \
//     LOG INSPECT_JSON OUT_DIR REQUIRED_CHANNELS CHANNEL=CLASS...
//
// LOG: an lcm-logger file. INSPECT_JSON: what `lasercam inspect LOG --json` printed; every
// channel's count must equal the count decoded here. OUT_DIR: the first message of each
// channel is drawn there as lcm-spy's message view (lcm.spy.ObjectPanel) would draw it,
// CHANNEL.png. REQUIRED_CHANNELS: comma-separated channels that must be in the log.
// CHANNEL=CLASS: the lasercam channels and their classes; an event on any other channel, of
// an unknown fingerprint or of another class fails the check, and so does an event that does
// not decode, leaves bytes over or does not encode back to the same bytes.
//
// Exit status: 0 all good, 1 a check failed (each failure printed), 2 a bad command line.

import java.awt.Color;
import java.awt.Graphics2D;
import java.awt.image.BufferedImage;
import java.io.ByteArrayInputStream;
import java.io.ByteArrayOutputStream;
import java.io.DataInput;
import java.io.DataInputStream;
import java.io.DataOutputStream;
import java.io.EOFException;
import java.io.File;
import java.lang.reflect.Constructor;
import java.nio.ByteBuffer;
import java.nio.charset.StandardCharsets;
import java.nio.file.Files;
import java.nio.file.Paths;
import java.util.Arrays;
import java.util.Map;
import java.util.TreeMap;
import java.util.regex.Matcher;
import java.util.regex.Pattern;
import javax.imageio.ImageIO;

public class LcmSpyCheck {
  static int failures = 0;

  static void fail(String what) {
    if (failures < 20) System.out.println("FAIL: " + what);
    ++failures;
  }

  static final class Channel {
    String expectedClass;
    Class<?> cls;
    long count;
    long bytes;
    boolean drawn;
  }

  public static void main(String[] args) throws Exception {
    if (args.length < 5) {
      System.err.println("usage: LcmSpyCheck LOG INSPECT_JSON OUT_DIR REQUIRED_CHANNELS CHANNEL=CLASS...");
      System.exit(2);
    }
    final String logPath = args[0];
    final String inspectJson = new String(Files.readAllBytes(Paths.get(args[1])), StandardCharsets.UTF_8);
    final File outDir = new File(args[2]);
    outDir.mkdirs();
    final String[] required = args[3].isEmpty() ? new String[0] : args[3].split(",");
    final Map<String, Channel> channels = new TreeMap<>();
    for (int i = 4; i < args.length; ++i) {
      final int eq = args[i].indexOf('=');
      if (eq <= 0) {
        System.err.println("bad CHANNEL=CLASS: " + args[i]);
        System.exit(2);
      }
      final Channel c = new Channel();
      c.expectedClass = args[i].substring(eq + 1);
      channels.put(args[i].substring(0, eq), c);
    }

    System.out.println("CLASSPATH=" + System.getenv("CLASSPATH"));
    final lcm.spy.LCMTypeDatabase types = new lcm.spy.LCMTypeDatabase();
    final lcm.logging.Log log = new lcm.logging.Log(logPath, "r");
    long events = 0;
    while (true) {
      final lcm.logging.Log.Event ev;
      try {
        ev = log.readNext();
      } catch (EOFException e) {
        break;
      }
      ++events;
      final Channel c = channels.get(ev.channel);
      if (c == null) {
        fail("event " + ev.eventNumber + " on channel " + ev.channel + ", not a lasercam channel");
        continue;
      }
      ++c.count;
      c.bytes += ev.data.length;
      if (ev.data.length < 8) {
        fail(ev.channel + " event " + ev.eventNumber + ": " + ev.data.length + " bytes, no fingerprint");
        continue;
      }
      final long fingerprint = ByteBuffer.wrap(ev.data, 0, 8).getLong();
      final Class<?> cls = types.getClassByFingerprint(fingerprint);
      if (cls == null) {
        fail(ev.channel + ": no class on CLASSPATH has fingerprint 0x" + Long.toHexString(fingerprint)
             + " (lcm-spy would show the type as unknown)");
        continue;
      }
      if (!cls.getName().equals(c.expectedClass)) {
        fail(ev.channel + ": fingerprint 0x" + Long.toHexString(fingerprint) + " is " + cls.getName()
             + ", expected " + c.expectedClass);
        continue;
      }
      c.cls = cls;
      final Object msg;
      final ByteArrayInputStream in = new ByteArrayInputStream(ev.data);
      try {
        final Constructor<?> ctor = cls.getConstructor(DataInput.class);
        msg = ctor.newInstance(new DataInputStream(in));
      } catch (Exception e) {
        final Throwable cause = e.getCause() != null ? e.getCause() : e;
        fail(ev.channel + " event " + ev.eventNumber + ": " + cls.getName() + " does not decode: " + cause);
        continue;
      }
      if (in.available() != 0) {
        fail(ev.channel + " event " + ev.eventNumber + ": " + in.available() + " of " + ev.data.length
             + " bytes left over after " + cls.getName());
      }
      final ByteArrayOutputStream again = new ByteArrayOutputStream();
      ((lcm.lcm.LCMEncodable) msg).encode(new DataOutputStream(again));
      if (!Arrays.equals(again.toByteArray(), ev.data)) {
        fail(ev.channel + " event " + ev.eventNumber + ": encodes back to other bytes");
      }
      if (!c.drawn) {
        c.drawn = true;
        draw(ev.channel, msg, ev.utime, new File(outDir, ev.channel + ".png"));
      }
    }
    log.close();

    for (String r : required) {
      final Channel c = channels.get(r);
      if (c == null || c.count == 0) fail("required channel " + r + " is not in the log");
    }
    long inspectEvents = jsonLong(inspectJson, "\"events\"\\s*:\\s*(\\d+)");
    if (inspectEvents != events) fail("read " + events + " events, lasercam inspect counted " + inspectEvents);
    for (Map.Entry<String, Channel> e : channels.entrySet()) {
      final Channel c = e.getValue();
      final long want = jsonLong(inspectJson,
          "\"" + Pattern.quote(e.getKey()) + "\"\\s*:\\s*\\{\\s*\"count\"\\s*:\\s*(\\d+)");
      final long wantCount = want < 0 ? 0 : want;
      if (c.count != wantCount) {
        fail(e.getKey() + ": decoded " + c.count + " messages, lasercam inspect counted " + wantCount);
      }
      if (c.count > 0) {
        System.out.printf("%-18s %7d messages %10d bytes  %s%n", e.getKey(), c.count, c.bytes,
                          c.cls != null ? c.cls.getName() : "?");
      }
    }
    System.out.println(events + " events; " + (failures == 0 ? "all decoded" : failures + " failures"));
    System.exit(failures == 0 ? 0 : 1);
  }

  // The first group of the first match, or -1.
  static long jsonLong(String json, String regex) {
    final Matcher m = Pattern.compile(regex).matcher(json);
    return m.find() ? Long.parseLong(m.group(1)) : -1;
  }

  static void setField(Object target, String name, Object value) throws Exception {
    final java.lang.reflect.Field f = lcm.spy.ObjectPanel.class.getDeclaredField(name);
    f.setAccessible(true);
    f.set(target, value);
  }

  // lcm-spy's message view of one message, painted into an image (no display needed).
  static void draw(String channel, Object msg, long utime, File png) {
    try {
      final lcm.spy.ObjectPanel panel = new lcm.spy.ObjectPanel(channel, new lcm.spy.ChartData(utime));
      // ObjectPanel.setObject(msg, utime) sets these two fields, then asks its window
      // (a JFrame, which a headless JVM cannot make) whether it is iconified: set them here.
      setField(panel, "o", msg);
      setField(panel, "utime", 0L);
      // In a scroll pane, as lcm-spy's viewer window holds it.
      final javax.swing.JScrollPane scroll = new javax.swing.JScrollPane(panel);
      panel.setViewport(scroll.getViewport());
      final int w = 900;
      final int h = 1200;
      scroll.setSize(w, h);
      scroll.doLayout();  // validate() lays out nothing without a window
      panel.setSize(w, h);
      // The first paint lays out the message's sections; the second draws the values of the
      // fields in the viewport (numbers are drawn only there, with their sparklines).
      BufferedImage img = null;
      for (int pass = 0; pass < 2; ++pass) {
        img = new BufferedImage(w, h, BufferedImage.TYPE_INT_RGB);
        final Graphics2D g = img.createGraphics();
        g.setColor(Color.WHITE);
        g.fillRect(0, 0, w, h);
        panel.paint(g);
        g.dispose();
      }
      ImageIO.write(img, "png", png);
    } catch (Throwable t) {
      fail(channel + ": lcm-spy's message view (lcm.spy.ObjectPanel) cannot draw it: " + t);
    }
  }
}
