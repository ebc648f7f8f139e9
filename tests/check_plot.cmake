# Opens a plot a CLI test wrote and checks that it is a real plot of the data:
#   PNG: the 8-byte signature, an IHDR chunk first with ${WIDTH} x ${HEIGHT} pixels, an
#        IEND chunk last (gnuplot finished the file);
#   SVG: an <svg> element of ${WIDTH} x ${HEIGHT} that is closed, every string of
#        ${TEXTS} ('|'-separated: titles, axis labels, series labels; one ending in '...'
#        a prefix) as a text element,
#        and at least ${MIN_CURVE_POINTS} points in its longest path (the data reached
#        gnuplot: a curve of N samples is a path of about N points).
# Usage: cmake -DFILE=… -DWIDTH=… -DHEIGHT=… [-DTEXTS=…] [-DMIN_CURVE_POINTS=…] -P check_plot.cmake
if(NOT EXISTS "${FILE}")
  message(FATAL_ERROR "${FILE} does not exist")
endif()
file(SIZE "${FILE}" size)
if(FILE MATCHES "\\.png$")
  file(READ "${FILE}" head LIMIT 24 HEX)
  if(NOT head MATCHES "^89504e470d0a1a0a0000000d49484452")
    message(FATAL_ERROR "${FILE}: no PNG signature and IHDR chunk: ${head}")
  endif()
  string(SUBSTRING "${head}" 32 8 width_hex)
  string(SUBSTRING "${head}" 40 8 height_hex)
  math(EXPR width "0x${width_hex}")
  math(EXPR height "0x${height_hex}")
  if(NOT width EQUAL WIDTH OR NOT height EQUAL HEIGHT)
    message(FATAL_ERROR "${FILE}: ${width} x ${height} pixels, expected ${WIDTH} x ${HEIGHT}")
  endif()
  math(EXPR tail_offset "${size} - 12")
  file(READ "${FILE}" tail OFFSET ${tail_offset} HEX)
  # The IEND chunk: length 0, type IEND, its CRC.
  if(NOT tail STREQUAL "0000000049454e44ae426082")
    message(FATAL_ERROR "${FILE}: does not end with an IEND chunk: ${tail}")
  endif()
  message("${FILE}: PNG ${width} x ${height}, ${size} bytes")
elseif(FILE MATCHES "\\.svg$")
  file(READ "${FILE}" svg)
  if(NOT svg MATCHES "<svg[^>]* width=\"${WIDTH}\" height=\"${HEIGHT}\"")
    message(FATAL_ERROR "${FILE}: no <svg> element of ${WIDTH} x ${HEIGHT}")
  endif()
  if(NOT svg MATCHES "</svg>[ \t\r\n]*$")
    message(FATAL_ERROR "${FILE}: the <svg> element is not closed (truncated file)")
  endif()
  if(TEXTS)
    string(REPLACE "|" ";" text_list "${TEXTS}")
    foreach(text IN LISTS text_list)
      # gnuplot's svg terminal writes each label as <text …><tspan …>label</tspan></text>
      # or directly as the text element's content; escape regex characters in the label.
      # A text ending in "..." is a prefix (a label with a computed number in it).
      set(end "<")
      if(text MATCHES "\\.\\.\\.$")
        string(REGEX REPLACE "\\.\\.\\.$" "" text "${text}")
        set(end "")
      endif()
      string(REGEX REPLACE "([][()+*.?^$\\\\])" "\\\\\\1" pattern "${text}")
      if(NOT svg MATCHES ">${pattern}${end}")
        message(FATAL_ERROR "${FILE}: no text element '${text}'")
      endif()
    endforeach()
  endif()
  if(MIN_CURVE_POINTS)
    # Each path's points are "M x,y L x,y …" (gnuplot may break long curves into
    # several paths); count the line-to commands of the longest.
    string(REGEX MATCHALL "<path[^>]* d='[^']*'" paths "${svg}")
    set(longest 0)
    foreach(path IN LISTS paths)
      string(REGEX MATCHALL "[ML][ \t\r\n]*-?[0-9.]+,-?[0-9.]+" points "${path}")
      list(LENGTH points count)
      if(count GREATER longest)
        set(longest ${count})
      endif()
    endforeach()
    if(longest LESS MIN_CURVE_POINTS)
      message(FATAL_ERROR "${FILE}: longest curve has ${longest} points, expected at least "
                          "${MIN_CURVE_POINTS}")
    endif()
    message("${FILE}: longest curve ${longest} points")
  endif()
  message("${FILE}: SVG ${WIDTH} x ${HEIGHT}, ${size} bytes")
else()
  message(FATAL_ERROR "${FILE}: neither .png nor .svg")
endif()
